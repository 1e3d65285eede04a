# yaml-language-server: $schema=./schema.json
# Rocket rises: only the rocket moves; the launch towers, sky and lights stay still.
name: rocket-rises
description: >-
  The rocket of the paper's translations (Fig. 10) rises while its launch pad stays still:
  on scikit-image's whole launch photograph, a rect region around the Falcon 9 and the sky
  above it (feathered over 6 px) gets an upward
  translation v0 growing from 0 to 8 px per frame (y up), eased in as a launch accelerates,
  its keyframe placed at 1.5 s. Outside the region the frames are the input exactly.
sample: ../samples/launch.png
reference_size: [320, 213]
fps: 12
loop: loop
region: {rect: [144, 4, 34, 204], feather: 6}    # x 144..177, y 4..207 (y up)
frames:
  - {}                                           # on the pad
  - at: 1.5s                                     # 17 in-betweens, accelerating
    y: {v0: 8}
    ease: in
