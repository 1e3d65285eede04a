"""The engine: the mathematics of motion on ndarrays, knowing nothing of files or presets.

It owns the 1D affine flow of eq. (6) (:mod:`.flow`), the Green's operator of eqs. (9)-(13)
and (22) in O(N) with its numba kernels (:mod:`.green`), where those kernels are cached
(:mod:`.jit`) and the threads that run them (:mod:`.threads`), the exact matching operator
M_U of eq. (8) (:mod:`.warp`), the published baselines — Acha-Peleg, Martinsen, Freeman — and
the one dispatch by method name (:mod:`.baselines`), the methods' names and option bounds
(:mod:`.options`), and the dtype and y-up conventions every operator shares
(:mod:`.imaging`). Everything here takes and returns arrays (OpenCV's conventions: BGR, the
input's dtype out) and may import only :mod:`motionfx.errors` from outside the engine; every
other layer builds on it. New operators (per-line flows, 2D affine passes) go here.
"""
