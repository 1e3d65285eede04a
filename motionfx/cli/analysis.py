"""``motionfx validate`` and ``validate-all``: a preset's motion estimated back from its
frames (:mod:`motionfx.analysis`)."""

from __future__ import annotations

from pathlib import Path

from ..errors import EstimationError, MotionfxError
from .plumbing import (
    _detail_preset,
    _log,
)


def cmd_validate(args) -> int:
    from ..analysis.estimate import format_table, to_json
    from ..analysis.validation import validate_frame
    from ..io import read_image
    from ..rendering.pipeline import DEFAULT_MAX_PIXELS, as_preset

    preset = as_preset(args.preset)
    if not preset.is_plain:
        raise MotionfxError(
            f"{preset.path}: validate estimates one affine motion of the whole frame, and "
            f"{preset.name!r} moves parts of it (region or layers); render it and check the "
            "region, or use 'motionfx dataset' for its per-pixel ground truth"
        )
    _detail_preset(preset, args)
    source = args.input or preset.sample
    image = read_image(source, max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS)
    schedule = preset.schedule((image.shape[1], image.shape[0]))
    if args.frame is None:
        # the keyframe that moves most: largest |u1| (|v2|), then largest |u0| (|v0|)
        def motion(f):
            flows = [fl for fl in (f.x, f.y) if fl is not None]
            return (
                not f.is_identity,
                max((abs(fl.u1) for fl in flows), default=0.0),
                max((abs(fl.u0) for fl in flows), default=0.0),
            )

        keys = [f for f in schedule if f.keyframe is not None] or schedule
        frame = max(keys, key=motion)
    elif args.frame < len(schedule):
        frame = schedule[args.frame]
    else:
        raise MotionfxError(
            f"--frame {args.frame} is outside the schedule of {preset.name!r}: "
            f"0 to {len(schedule) - 1}"
        )
    if frame.is_identity:
        raise MotionfxError(
            f"frame {frame.index} of {preset.name!r} is the input itself: nothing to validate"
        )
    method = args.method or preset.method
    try:
        estimate, rows = validate_frame(
            image, frame, method, preset.method_options(method), n_frames=len(schedule)
        )
    except EstimationError as exc:  # say which input and frame could not be estimated
        raise EstimationError(f"{source}: frame {frame.index}: {exc}") from None
    if args.json:
        print(to_json(rows, preset=preset.name, frame=frame.index, method=method))
    else:
        print(
            f"{preset.name}: frame {frame.index}, method {method}, estimated from "
            f"{estimate.pixels} textured pixels"
        )
        print(format_table(rows))
    return 0


def cmd_validate_all(args) -> int:
    from ..analysis.validation import write_report

    write_report(Path(args.output))
    _log.info(f"validation report -> {args.output}")
    return 0
