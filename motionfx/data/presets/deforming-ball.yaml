# yaml-language-server: $schema=./schema.json
# Deforming ball: the paper's Fig. 15 (Section 4, "Deforming ball"; its Table 5).
name: deforming-ball
description: >-
  Deforming (squeezing) ball of the paper's Fig. 15, horizontal filtering only, x_U = 56 at
  the centre of a 113x101 ball on a black background, with all eight settings
  (u0, u1) = (-16, 0.286), (-12, 0.215), (-8, 0.214), (-4, 0.071), (4, -0.071),
  (8, -0.214), (12, -0.215), (16, -0.286). The printed u1 = +-0.214 for u0 = -+8 is 50 % off
  8/56 = 0.143 (a misprint), so those two are given as u0 and x_U. In-betweens: three from
  the input to the first setting, one (the input, u0 = 0) between -4 and 4; played forth
  and back.
sample: ../samples/ball.png
reference_size: [113, 101]
fps: 12
loop: pingpong
frames:
  - tween: 3                            # the input image; in-betweens u0 = -4, -8, -12
  - x: {u0: -16, u1: 0.286, x_U: 56}    # 16/56 = 0.2857
  - x: {u0: -12, u1: 0.215, x_U: 56}    # 12/56 = 0.2143: 0.3 % off
  # Printed (-8, 0.214): 8/56 = 0.1429, 50 % off; kept u0 and the fixed point x_U = 56.
  - x: {u0: -8, x_U: 56}
  - x: {u0: -4, u1: 0.071, x_U: 56}     # 4/56 = 0.0714
    tween: 1                            # u0 = 0: the input itself
  - x: {u0: 4, u1: -0.071, x_U: 56}
  # Printed (8, -0.214): as above.
  - x: {u0: 8, x_U: 56}
  - x: {u0: 12, u1: -0.215, x_U: 56}
  - x: {u0: 16, u1: -0.286, x_U: 56}
