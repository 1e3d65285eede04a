"""``motionfx capture`` (a clip's camera motion into a preset) and ``motionfx motionmap`` (its
local motion coefficients): :mod:`motionfx.analysis.capture`, :mod:`motionfx.analysis.motionmap`.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from ..errors import MotionfxError, OutputError
from .arguments import _positive_float, _positive_int, add_max_pixels
from .plumbing import _log


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def _tiles(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: give tile counts across the width, e.g. 12,6"
        ) from None


def _range(text: str):
    from ..analysis.capture import parse_range

    try:
        return parse_range(text)
    except MotionfxError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_parsers(sub, methods) -> None:
    """The two commands' sub-parsers (called by :func:`motionfx.cli.main.build_parser`)."""
    p = sub.add_parser("capture", help="capture a clip's camera motion into a preset (motion.yaml)")
    p.add_argument("clip", help="a video, or an image sequence (folder or %%05d pattern)")
    p.add_argument("-o", "--output", required=True, help="the preset to write (.yaml)")
    p.add_argument(
        "--model",
        choices=("translation", "zoom", "separable", "affine"),
        default="zoom",
        help="what the camera may do: translation; zoom (pan + one scale, default); "
        "separable (a scale per axis); affine (needs rotation keyframes)",
    )
    p.add_argument(
        "--smooth",
        type=_float,
        default=0.0,
        metavar="SECONDS",
        help="zero-phase Gaussian of the path, its standard deviation in s (stabilised "
        "motion; default 0: the shake kept)",
    )
    p.add_argument(
        "--scale",
        type=_float,
        default=1.0,
        metavar="K",
        help="exaggerate (>1) or tame (<1) the motion: each frame's map to the power K",
    )
    p.add_argument(
        "--range",
        type=_range,
        default=(0.0, None),
        dest="time_range",
        metavar="START-END",
        help="seconds of the clip to capture (2-5.5; 2- to the end)",
    )
    p.add_argument(
        "--fps",
        type=_positive_float,
        help="the preset's frame rate (default: the clip's; "
        "25 for an image sequence); the path is resampled",
    )
    p.add_argument(
        "--sample",
        metavar="IMAGE",
        help="the preset's default still (default: the clip's first frame, written beside "
        "the preset as NAME.still.png)",
    )
    p.add_argument("--method", choices=methods, help="the preset's method (default green)")
    p.add_argument("--force", action="store_true", help="replace existing files")
    p.add_argument(
        "--json",
        action="store_true",
        help="print the fits (per frame: residual, inlier fraction) as JSON",
    )
    add_max_pixels(p)

    p = sub.add_parser(
        "motionmap", help="maps of a clip's local motion coefficients (.png picture, .npz arrays)"
    )
    p.add_argument("clip", help="a video, or an image sequence (folder or %%05d pattern)")
    p.add_argument(
        "-o",
        "--output",
        required=True,
        action="append",
        help="map.png (the picture) or map.npz (the arrays); may be given twice",
    )
    p.add_argument(
        "--tiles",
        type=_tiles,
        default=(12, 6),
        metavar="N,N",
        help="tiles across the width, one per scale (default 12,6)",
    )
    p.add_argument(
        "--step",
        type=_positive_int,
        default=1,
        metavar="N",
        help="frames between the two of a pair (default 1)",
    )
    p.add_argument(
        "--range",
        type=_range,
        default=(0.0, None),
        dest="time_range",
        metavar="START-END",
        help="seconds of the clip to analyse",
    )
    p.add_argument("--fps", type=_positive_float, help="an image sequence's frame rate")
    p.add_argument("--no-clobber", action="store_true", help="refuse to replace an output")
    p.add_argument("--json", action="store_true", help="print a summary per scale as JSON")
    add_max_pixels(p)


def _max_pixels(args):
    from ..io.formats import DEFAULT_MAX_PIXELS

    return args.max_pixels or DEFAULT_MAX_PIXELS


def cmd_capture(args) -> int:
    import json

    from ..analysis.capture import capture

    output = Path(args.output)
    if output.suffix.lower() not in (".yaml", ".yml"):  # before the clip is read
        raise OutputError(f"{output}: a preset file ends in .yaml (or .yml)")
    if not args.force and os.path.lexists(output):
        raise OutputError(f"{output}: already exists; not replaced (--force replaces it)")
    if args.model == "affine":
        from ..analysis.capture import _AFFINE_NEEDS

        raise MotionfxError(_AFFINE_NEEDS)
    result = capture(
        args.clip,
        model=args.model,
        smooth=args.smooth,
        scale=args.scale,
        time_range=args.time_range,
        fps=args.fps,
        max_pixels=_max_pixels(args),
        on_note=_log.warning,
    )
    preset = result.write(output, sample=args.sample, overwrite=args.force, method=args.method)
    if args.json:
        print(json.dumps(result.to_json()))
    held = sum(f.held for f in result.fits)
    _log.info(
        f"{args.clip}: {len(result.matrices)} frames ({args.model}), "
        f"{len(preset.keyframes)} keyframes -> {output}" + (f"; {held} held" if held else "")
    )
    return 0


def cmd_motionmap(args) -> int:
    import json

    from ..analysis.motionmap import motion_map
    from ..io.formats import IMAGE_EXTENSIONS

    for out in args.output:  # every output checked before the clip is read
        ext = Path(out).suffix.lower()
        if ext != ".npz" and ext not in IMAGE_EXTENSIONS:
            raise OutputError(
                f"{out}: a motion map is written as .npz (the arrays) or an image such as "
                ".png (the picture)"
            )
        if args.no_clobber and os.path.lexists(out):
            raise OutputError(f"{out}: already exists; not replaced (--no-clobber)")
    result = motion_map(
        args.clip,
        tiles=args.tiles,
        step=args.step,
        time_range=args.time_range,
        fps=args.fps,
        max_pixels=_max_pixels(args),
        on_note=_log.warning,
    )
    for out in args.output:
        result.write(out, overwrite=not args.no_clobber)
        _log.info(f"motion map -> {out}")
    if args.json:
        print(
            json.dumps(
                {
                    "clip": str(args.clip),
                    "size": list(result.size),
                    "pairs": len(result.pairs),
                    "scales": [
                        {
                            "tile": m.tile,
                            "rows": int(m.u.shape[1]),
                            "columns": int(m.u.shape[2]),
                            "mean_u": round(float(m.u.mean()), 4),
                            "mean_v": round(float(m.v.mean()), 4),
                            "mean_divergence": round(float(m.divergence.mean()), 6),
                            "mean_curl": round(float(m.curl.mean()), 6),
                            "median_residual": round(float(_median(m.residual)), 4),
                        }
                        for m in result.scales
                    ],
                }
            )
        )
    return 0


def _median(values) -> float:
    import numpy as np

    return float(np.median(values))


#: The commands of this module, for :data:`motionfx.cli.main._COMMANDS`.
COMMANDS = {"capture": cmd_capture, "motionmap": cmd_motionmap}
