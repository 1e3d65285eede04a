# yaml-language-server: $schema=../schema.json
# Ken Burns: a slow, eased zoom-and-pan over a photograph (docs/camera.md).
name: ken-burns
description: >-
  A 10-second Ken Burns move at 1080p and 30 fps over the bundled 4000x3000 valley: from
  1.1x on the left of the ridge to 1.6x on the peak at the right, eased in and out, blurred
  by each frame's own motion through a 180-degree shutter. The view samples the full
  photograph, so the zoom shows its own detail.
sample: ../../samples/valley.jpg
reference_size: [4000, 3000]
fps: 30
loop: none
method: green
blur: shutter
shutter: 180
duration: 10s
output_size: [1920, 1080]
fit: cover
frames:
  - camera: {zoom: 1.1, center: [1900, 1600]}   # pixels of the photo, y down
  - camera: {zoom: 1.6, center: [2400, 1250]}
    at: 10s                                      # the last frame: frame 299
    ease: in-out
