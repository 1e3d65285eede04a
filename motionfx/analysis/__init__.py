"""Analysis: what motion a pair of frames shows, and whether a render did what it was asked.

It owns affine motion estimation between two frames, eq. (16) and the paper's tables
(:mod:`.estimate`), and the paper's appendix redone — every preset rendered, estimated by
this estimator and by OpenCV's ECC, set beside the flow that made it — which writes
``docs/validation.md`` (:mod:`.validation`). It may import the engine, ``io``, ``presets``
and ``rendering``, never the workflows or the command line. Motion captured from footage and
maps of local motion coefficients go here next.
"""
