# yaml-language-server: $schema=./schema.json
# Tilt: a shear, the towers and the rocket lean (the paper's eq. 16).
name: tilt
description: >-
  The launch towers and rocket of the paper's translations (Fig. 10) lean right and back: a
  horizontal shear of the whole frame about the middle of its bottom row, the verticals
  leaning by up to 6 degrees per frame (x' = x + tan(6 deg)(y - 0)), a general 2D affine
  flow of eq. (16) (Section 2.3) beyond its separable eq. (22). The tops move most and blur
  most, the ground stays. Four in-betweens, eased, played forth and back.
sample: ../samples/rocket.png
reference_size: [192, 128]
fps: 12
loop: pingpong
method: green
frames:
  - tween: 4                            # the input image
  - shear: 6                            # degrees: the verticals lean right, the top moves
    center: [95.5, 0]                   # by tan(6 deg) x 127 = 13 px; the bottom row stays
    ease: in-out
