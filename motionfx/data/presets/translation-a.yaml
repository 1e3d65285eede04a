# yaml-language-server: $schema=./schema.json
# 2D translation A: the paper's Fig. 10 (Section 4, "2D translation A").
name: translation-a
description: >-
  Horizontal translation of the paper's Fig. 10: (u0, u1) = (1, 0.001), (2, 0.002), ...,
  (7, 0.007) with the fixed point x_U = -1000 far outside the image, so that the motion and
  its blur grow to the right and with time. The paper does not print the image size: 192x128
  is used here. Played forth and back, no tweening (the paper's steps are 1 px already).
sample: ../samples/rocket.png
reference_size: [192, 128]
fps: 12
loop: pingpong
frames:
  - {}                                  # the input image
  - x: {u0: 1, u1: 0.001, x_U: -1000}
  - x: {u0: 2, u1: 0.002, x_U: -1000}
  - x: {u0: 3, u1: 0.003, x_U: -1000}
  - x: {u0: 4, u1: 0.004, x_U: -1000}   # shown in Fig. 10
  - x: {u0: 5, u1: 0.005, x_U: -1000}
  - x: {u0: 6, u1: 0.006, x_U: -1000}
  - x: {u0: 7, u1: 0.007, x_U: -1000}   # shown in Fig. 10
