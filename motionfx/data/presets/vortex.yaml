# yaml-language-server: $schema=./schema.json
# Vortex: zoom and rotation about one point, a spiral (the paper's eq. 16).
name: vortex
description: >-
  A spiral into the cat's eye of the paper's Fig. 16: a zoom-in about the eye's centre, the
  funny-eye's fixed point (92, 78), with a rotation about that same point (its default
  centre), the general 2D affine flow of eq. (16) (Section 2.3). Every pixel moves on a
  spiral around the eye and blurs along it, more the farther it is; the eye itself stays
  sharp. Five in-betweens, eased, played forth and back.
sample: ../samples/eye.png
reference_size: [184, 156]
fps: 12
loop: pingpong
method: green
frames:
  - tween: 5                            # the input image
  - x: {u1: 0.06, x_U: 92}              # a zoom about the eye (6 % per frame) ...
    y: {v2: 0.06, y_V: 78}
    rotate: 10                          # ... turning 10 degrees about its fixed point
    ease: in-out
