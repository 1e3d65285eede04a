# yaml-language-server: $schema=../schema.json
# The paper's Fig. 8 comparison case, used by `make compare` (not a bundled animation preset).
name: fig8
description: >-
  Zoom motion blur of the paper's Fig. 8: (u0, u1, x_U) = (v0, v2, y_V) = (-4, 0.0625, 64) on
  the 128x128 zoom sample, Acha-Peleg with a Gaussian of sigma 5, Martinsen with blur length
  7 about c = (64, 64), and the Green's filter. The Fig. 8 frame is schedule frame 4.
sample: ../../samples/zoom.png
reference_size: [128, 128]
fps: 4
loop: pingpong
method: green
options:
  acha-peleg: {sigma: 5}
  martinsen: {length: 7}
frames:
  - tween: 3                         # the input, then three in-betweens (for the video)
  - x: {u0: -4, u1: 0.0625, x_U: 64}
    y: {v0: -4, v2: 0.0625, y_V: 64}
