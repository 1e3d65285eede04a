"""``motionfx render``, ``render-all``, ``compare`` and ``compare-all``: calls of
:func:`motionfx.render` and the comparison renderers, reported on stderr."""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..errors import MotionfxError
from ..presets import PRESETS_DIR
from .plumbing import (
    _detail_preset,
    _log,
)


def _render_kwargs(args) -> dict:
    from ..rendering.pipeline import DEFAULT_MAX_PIXELS, Encoding

    encoding = Encoding(
        codec=args.codec,
        quality=args.quality,
        compression_level=args.compression_level,
        audio=not args.no_audio,
    )
    return dict(
        fps=args.fps,
        size=args.size,
        quiet=args.quiet,
        overwrite=not args.no_clobber,
        max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS,
        encoding=encoding,
    )


def _notes(summary) -> None:
    for note in summary.notes:  # what the user should know about the result (-q hides it)
        _log.warning(note)


def cmd_render(args) -> int:
    from ..rendering.api import render
    from ..rendering.cluster import scheduler_address
    from ..rendering.pipeline import as_preset

    preset = as_preset(args.preset)
    _detail_preset(preset, args)
    summary = render(
        preset,
        args.input,
        args.output,
        method=args.method,
        frame=args.frame,
        workers=args.workers,
        scheduler=scheduler_address(args.scheduler),
        blur=args.blur,
        shutter=args.shutter,
        duration=args.duration,
        repeat=args.repeat,
        **_render_kwargs(args),
    )
    _notes(summary)
    if args.json:  # the result asked for: stdout, even with -q
        w, h = summary.size
        print(
            json.dumps(
                {
                    "preset": preset.name,
                    "frames": summary.frames,
                    "size": [w, h],
                    "seconds": summary.seconds,
                    "output": os.path.abspath(summary.output),
                }
            )
        )
    else:
        _log.info(f"{preset.name}: {summary}")
    return 0


def cmd_render_all(args) -> int:
    from ..presets import list_presets
    from ..rendering.api import render

    out = Path(args.out)
    suffixes = [f".{ext.strip().lstrip('.')}" for ext in args.formats.split(",") if ext.strip()]
    if not suffixes:
        raise MotionfxError(f"--formats {args.formats!r} names no format; give e.g. mp4,gif")
    for preset in list_presets():
        outputs = [out / f"{preset.name}{suffix}" for suffix in suffixes]
        summary = render(preset, output=outputs, quiet=args.quiet)
        also = "".join(f", {p.name}" for p in outputs[1:])
        _log.info(f"{preset.name}: {summary}{also}")
    return 0


def cmd_compare(args) -> int:
    from .. import io as media
    from ..rendering.pipeline import as_preset, comparison_still, render_comparison

    preset = as_preset(args.preset)
    kwargs = _render_kwargs(args)
    if args.still is not None:
        output = Path(
            args.output or Path("out") / "compare" / f"{preset.name}-frame{args.still}.png"
        )
        del kwargs["encoding"]
        media.check_image_output(output, overwrite=kwargs["overwrite"])  # before computing
        figure = comparison_still(
            preset,
            args.still,
            args.input,
            methods=args.methods,
            size=kwargs["size"],
            max_pixels=kwargs["max_pixels"],
        )
        media.write_image(output, figure, overwrite=kwargs["overwrite"])
        _log.info(
            f"{preset.name}: frame {args.still}, {figure.shape[1]}x{figure.shape[0]} -> {output}"
        )
        return 0
    summary = render_comparison(preset, args.input, args.output, methods=args.methods, **kwargs)
    _notes(summary)
    _log.info(f"{preset.name}: {summary}")
    return 0


FIG8_PRESET = PRESETS_DIR / "extra" / "fig8.yaml"  # also found by name: 'motionfx compare fig8'


def cmd_compare_all(args) -> int:
    from .. import io as media
    from ..presets import list_presets, load_preset
    from ..rendering.pipeline import comparison_still, render_comparison

    out = Path(args.out)
    fig8 = load_preset(FIG8_PRESET)
    media.check_image_output(out / "fig8.png")  # a bad --out fails before any computing
    still = comparison_still(fig8, next(f.index for f in fig8.schedule() if f.keyframe == 1))
    media.write_image(out / "fig8.png", still)
    _log.info(f"fig8: still {still.shape[1]}x{still.shape[0]} -> {out / 'fig8.png'}")
    _log.info(f"fig8: {render_comparison(fig8, output=out / 'fig8.mp4', quiet=args.quiet)}")
    for preset in list_presets():
        summary = render_comparison(preset, output=out / f"{preset.name}.mp4", quiet=args.quiet)
        _log.info(f"{preset.name}: {summary}")
    return 0
