# yaml-language-server: $schema=../schema.json
# Dutch push: a slow push-in that rolls into a dutch angle (docs/camera.md, "A camera that turns").
name: dutch-push
description: >-
  A 4-second push-in at 720p and 30 fps towards the peaks, from 1.15x to 1.6x, the picture
  turning 6 degrees counter-clockwise on the way (the camera rolls into a dutch angle), eased
  at both ends, blurred by a 180-degree shutter: the blur of the roll runs around the frame's
  centre and grows with the distance from it.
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
  - camera: {zoom: 1.15, center: [0.5, 0.5]}
  - camera: {zoom: 1.6, center: [2400, 1000], rotate: 6}
    at: 4s
    ease: in-out
