# yaml-language-server: $schema=../schema.json
# Pan across: a level pan along the shore at constant speed (docs/camera.md).
name: pan-across
description: >-
  A 6-second pan from left to right along the shore at 720p and 30 fps, at 1.5x, at a
  constant 6.8 px per frame, looped back and forth; a 180-degree shutter blurs it by 3.4 px.
sample: ../../samples/valley.jpg
reference_size: [4000, 3000]
fps: 30
loop: pingpong
method: green
blur: shutter
shutter: 180
duration: 6s
output_size: [1280, 720]
frames:
  - camera: {zoom: 1.5, center: [1400, 1900]}
  - camera: {zoom: 1.5, center: [2600, 1900]}
    at: 6s
