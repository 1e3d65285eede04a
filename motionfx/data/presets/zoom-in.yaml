# yaml-language-server: $schema=./schema.json
# Zoom-in: the paper's Fig. 14 (Section 4, "Zoom-in"; validated in its Table 2).
name: zoom-in
description: >-
  Zoom-in of the paper's Fig. 14: a focus of expansion at the centre of a 128x128 face,
  (u0, u1, x_U) = (v0, v2, y_V) = (-2, 0.031, 64) for the second frame and (-4, 0.063, 64)
  for the third, both filtered from the input. Three in-betweens are tweened between the
  paper's frames, played forth and back.
sample: ../samples/zoom.png
reference_size: [128, 128]
fps: 12
loop: pingpong
method: green
frames:
  - tween: 3                            # the input image (the paper's first frame)
  - x: {u0: -2, u1: 0.031, x_U: 64}     # 2/64 = 0.03125: 0.8 % from the printed 0.031
    y: {v0: -2, v2: 0.031, y_V: 64}
    tween: 3
  - x: {u0: -4, u1: 0.063, x_U: 64}     # 4/64 = 0.0625: 0.8 % off
    y: {v0: -4, v2: 0.063, y_V: 64}
