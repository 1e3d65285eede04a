# yaml-language-server: $schema=./schema.json
# Beating heart: a heart-shaped region of a full photograph pulses, the rest stays still.
name: beating-heart
description: >-
  A heart beats on the astronaut's chest: a heart-shaped polygon region (feathered over 4 px)
  of the whole photograph expands about its centre (138, 80) on both axes and relaxes, as the
  paper's pulsating heart (Fig. 12) does on a black background, while every pixel outside the
  region and its feather stays the input exactly. Keyframes placed in seconds (at), the beat
  eased in and out; it loops.
sample: ../samples/astronaut.png
reference_size: [256, 256]
fps: 12
loop: loop
region:
  # y up from the bottom row, in the reference size's pixels
  polygon: [[138, 88], [139, 90], [143, 96], [151, 98], [159, 94], [162, 86], [159, 77],
            [151, 69], [143, 62], [139, 57], [138, 54], [137, 57], [133, 62], [125, 69],
            [117, 77], [114, 86], [117, 94], [125, 98], [133, 96], [137, 90]]
  feather: 4
frames:
  - ease: in-out                        # the input, the heart at rest; the loop eases back to it
  - at: 0.25s                           # systole: expansion about the heart's centre
    x: {u1: 0.3, x_U: 138}
    y: {v2: 0.3, y_V: 80}
    ease: out
    tween: 5                            # relaxes over 6 frames
  - at: 0.75s                           # diastole: slightly contracted
    x: {u1: -0.1, x_U: 138}
    y: {v2: -0.1, y_V: 80}
    ease: in-out
    tween: 3                            # back to rest: the loop restarts
