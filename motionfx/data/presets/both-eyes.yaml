# yaml-language-server: $schema=./schema.json
# Both eyes: two layers, mirrored funny-eye motions in the two eyes of a portrait.
name: both-eyes
description: >-
  The paper's funny eye (Fig. 16) on both eyes of a real face: two layers, each with an
  ellipse region on one eye of the astronaut's portrait. The left eye (as seen) stretches
  wide and squeezes flat while the right one does the mirror motion, squeezing narrow and
  stretching tall: a saddle about each eye's centre, with the axes swapped. The rest of the
  face is the input, bit for bit. Eased with a sine, played forth and back.
sample: ../samples/portrait.png
reference_size: [240, 240]
fps: 12
loop: pingpong
layers:
  - name: left-eye
    region: {ellipse: [84, 141, 17, 10], feather: 5}  # y up: row 98 of 240
    frames:
      - tween: 5
      - x: {u1: 0.35, x_U: 84}          # horizontal expansion about the eye's centre
        y: {v2: -0.3, y_V: 141}         # vertical contraction
        ease: sine
  - name: right-eye
    region: {ellipse: [155, 140, 17, 10], feather: 5}
    frames:
      - tween: 5
      - x: {u1: -0.3, x_U: 155}         # the mirror: horizontal contraction
        y: {v2: 0.35, y_V: 140}         # vertical expansion
        ease: sine
