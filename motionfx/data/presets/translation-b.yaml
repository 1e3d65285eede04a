# yaml-language-server: $schema=./schema.json
# 2D translation B: the paper's Fig. 11 (Section 4, "2D translation B").
name: translation-b
description: >-
  Diagonal translation (leftwards and down) of the paper's Fig. 11: (u0, u1) = (-2, 0.008),
  (-4, 0.016), (-8, 0.031) with (v0, v2) = (-1, 0.004), (-2, 0.008), (-4, 0.016); the fixed
  points (near x = y = 250) lie outside the image. The paper does not print the image size:
  192x128 is used here. In-betweens are tweened between the paper's frames (one, one, then
  three across the larger last step), played forth and back.
sample: ../samples/rocket.png
reference_size: [192, 128]
fps: 12
loop: pingpong
frames:
  - tween: 1                            # the input image
  - x: {u0: -2, u1: 0.008}              # second frame
    y: {v0: -1, v2: 0.004}
    tween: 1
  - x: {u0: -4, u1: 0.016}              # third frame
    y: {v0: -2, v2: 0.008}
    tween: 3
  - x: {u0: -8, u1: 0.031}              # fourth frame
    y: {v0: -4, v2: 0.016}
