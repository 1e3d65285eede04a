# yaml-language-server: $schema=./schema.json
# Wheel: a rotating region on a photograph, the rest of it still (the paper's eq. 16).
name: wheel
description: >-
  The cup and saucer of the uniform flow's photograph (the paper's Fig. 9) turn like a
  record on a turntable while the table stays still: an ellipse region over the saucer
  (feathered over 4 px) rotates about the saucer's centre by up to 10 degrees per frame, a
  general 2D affine flow of eq. (16) (Section 2.3). The handle and the spoon sweep round and
  blur along their arcs; outside the region the frames are the input exactly. Six
  in-betweens, eased, played forth and back.
sample: ../samples/coffee.png
reference_size: [192, 128]
fps: 12
loop: pingpong
method: green
region: {ellipse: [89, 72, 66, 54], coords: image, feather: 4}   # the saucer, y down
frames:
  - tween: 6                            # the input image
  - rotate: -10                         # clockwise, as a turntable seen from above ...
    center: [89, 55]                    # ... about the saucer's centre, y up: 127 - 72
    ease: in-out
