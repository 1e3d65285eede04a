# yaml-language-server: $schema=./schema.json
# Funny eye: the paper's Fig. 16 (Section 4, "Funny eye"; validated in its Table 3).
name: funny-eye
description: >-
  Funny eye of the paper's Fig. 16: a horizontal expansion with a vertical contraction, a
  saddle point at the centre (92, 78) of a 184x156 eye: (u0, u1, x_U) = (-2, 0.022, 92),
  (-4, 0.043, 92), (-6, 0.065, 92) with (v0, v2, y_V) = (2, -0.026, 78), (4, -0.051, 78),
  (6, -0.077, 78). Three in-betweens are tweened between the paper's frames, played forth
  and back.
sample: ../samples/eye.png
reference_size: [184, 156]
fps: 12
loop: pingpong
frames:
  - tween: 3                            # the input image
  - x: {u0: -2, u1: 0.022, x_U: 92}     # 2/92 = 0.0217: 1.2 % off
    y: {v0: 2, v2: -0.026, y_V: 78}     # -2/78 = -0.0256: 1.4 % off
    tween: 3
  - x: {u0: -4, u1: 0.043, x_U: 92}     # 0.0435: 1.1 % off
    y: {v0: 4, v2: -0.051, y_V: 78}     # -0.0513: 0.6 % off
    tween: 3
  - x: {u0: -6, u1: 0.065, x_U: 92}     # 0.0652: 0.3 % off
    y: {v0: 6, v2: -0.077, y_V: 78}     # -0.0769: 0.1 % off
