# yaml-language-server: $schema=./schema.json
# Spin: a whole-frame roll, beyond the paper's separable flows (its eq. 16, Section 2.3).
name: spin
description: >-
  A camera roll of the whole frame, the general 2D affine flow of the paper's eq. (16)
  (Section 2.3) that its separable filter of eq. (22) cannot do: the face turns about the
  image centre by up to 8 degrees per frame, each frame filtered from the input by three
  exact 1D Green's passes (a Paeth three-shear decomposition), so that the blur grows with
  the distance from the centre. Five in-betweens, eased, played forth and back.
sample: ../samples/zoom.png
reference_size: [128, 128]
fps: 12
loop: pingpong
method: green
frames:
  - tween: 5                            # the input image
  - rotate: 8                           # degrees per frame, counter-clockwise, about the
    ease: in-out                        # image centre (63.5, 63.5): no flow, no center given
