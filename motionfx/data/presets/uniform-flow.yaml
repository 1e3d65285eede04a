# yaml-language-server: $schema=./schema.json
# Uniform flow (u1 = 0): the paper's Fig. 9 (Section 4), the Green's filter of eq. (4).
name: uniform-flow
description: >-
  Uniform horizontal flow of the paper's Fig. 9 (u1 = 0, theta = 0, no fixed point):
  u0 = 1, 2, ..., 8, the increasing series the paper uses for its rotation impression
  (Fig. 9 shows u0 = 3 and 6). The paper does not print the image size: 192x128 is used here.
  Played forth and back, no tweening.
sample: ../samples/coffee.png
reference_size: [192, 128]
fps: 12
loop: pingpong
frames:
  - {}                                  # the input image
  - x: {u0: 1, u1: 0}
  - x: {u0: 2, u1: 0}
  - x: {u0: 3, u1: 0}                   # shown in Fig. 9
  - x: {u0: 4, u1: 0}
  - x: {u0: 5, u1: 0}
  - x: {u0: 6, u1: 0}                   # shown in Fig. 9
  - x: {u0: 7, u1: 0}
  - x: {u0: 8, u1: 0}
