# yaml-language-server: $schema=../schema.json
# Dolly-in: a steady push towards the peaks (docs/camera.md).
name: dolly-in
description: >-
  A 4-second push-in at 720p and 30 fps, from the whole fitted valley to 2x on the peaks,
  the zoom growing by equal ratios in equal times, eased at both ends, blurred by a
  180-degree shutter.
sample: ../../samples/valley.jpg
reference_size: [4000, 3000]
fps: 30
loop: none
method: green
blur: shutter
shutter: 180
duration: 4s
output_size: [1280, 720]
frames:
  - camera: {zoom: 1.0, center: [0.5, 0.5]}     # fractions: the centre of the photo
  - camera: {zoom: 2.0, center: [2400, 1000]}
    at: 4s
    ease: in-out
