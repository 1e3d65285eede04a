# yaml-language-server: $schema=./schema.json
# Zoom-out: the paper's Fig. 13 (Section 4, "Zoom-out"; validated in its Table 1).
name: zoom-out
description: >-
  Zoom-out of the paper's Fig. 13: a focus of contraction at the centre of a 128x128 face,
  (u0, u1, x_U) = (v0, v2, y_V) = (2, -0.03, 64) for the second frame and (3, -0.044, 64)
  for the third. The third triple is inconsistent (-3/64 = -0.0469 is 6.5 % from the printed
  -0.044), so it is given as u0 = 3, x_U = 64, the paper's independent parameters (Section 3),
  which keeps the focus at the centre. Three in-betweens are tweened between the paper's
  frames, played forth and back.
sample: ../samples/zoom.png
reference_size: [128, 128]
fps: 12
loop: pingpong
frames:
  - tween: 3                            # the input image
  - x: {u0: 2, u1: -0.03, x_U: 64}      # -2/64 = -0.03125: 4.2 % from the printed -0.03
    y: {v0: 2, v2: -0.03, y_V: 64}
    tween: 3
  # Printed (3, -0.044, 64): -0.044 is 6.5 % from -3/64 = -0.046875, outside the 5 % rule.
  # Kept: u0 and x_U (Section 3 picks them as the free parameters; Table 1's estimated
  # u1 = -0.0467 matches -3/64 better than -0.044).
  - x: {u0: 3, x_U: 64}
    y: {v0: 3, y_V: 64}
