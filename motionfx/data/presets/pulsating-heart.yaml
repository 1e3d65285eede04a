# yaml-language-server: $schema=./schema.json
# Pulsating heart: the paper's Fig. 12 (Section 4, "Pulsating heart"; its Table 4).
name: pulsating-heart
description: >-
  Pulsating heart of the paper's Fig. 12, horizontal filtering only: an expansion
  (u0, u1, x_U) = (-2, 0.015, 137) then a contraction (2, -0.015, 137) about the vertical
  centre line of a heart on a black background. The paper prints the size as 254 x 273, but
  puts x_U = 137 at the centre and uses (cx, cy) = (137, 127) in Table 4, so the image is
  273 wide and 254 high. In-betweens are tweened through the input (u0 = 0) and back, and
  the sequence loops: a heartbeat.
sample: ../samples/heart.png
reference_size: [273, 254]
fps: 12
loop: loop
frames:
  - tween: 2                            # the input image
  - x: {u0: -2, u1: 0.015, x_U: 137}    # expansion; 2/137 = 0.0146: 2.7 % off
    tween: 3                            # -1, 0 (the input), 1
  - x: {u0: 2, u1: -0.015, x_U: 137}    # contraction
    tween: 2                            # back towards the input: the loop restarts there
