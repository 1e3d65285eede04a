"""``motionfx batch`` and ``motionfx dataset``: many renders on a local or remote Dask cluster
(:mod:`motionfx.workflows`)."""

from __future__ import annotations

from .plumbing import (
    _log,
)


def _batch_client(args):
    """The Dask client of a batch: none with --workers 0 (in this process), else
    :func:`motionfx.rendering.cluster.open_client`."""
    import contextlib

    if args.workers == 0 and args.scheduler is None:
        return contextlib.nullcontext(None)
    from ..rendering.cluster import open_client

    return open_client(workers=args.workers, scheduler=args.scheduler)


def _batch_report(item) -> None:
    if item.status == "failed":
        _log.error(item.line())
    else:
        _log.debug(f"{item.input}: {item.status} -> {item.output}")


def _batch_done(summary, args, what: str) -> int:
    import json

    if args.json:  # the result asked for: stdout, even with -q
        print(json.dumps(summary.to_json()))
    if summary.failed:
        _log.error(f"{what}: {summary}")
        return 2
    _log.info(f"{what}: {summary}")
    return 0


def cmd_batch(args) -> int:
    from ..rendering.pipeline import DEFAULT_MAX_PIXELS, Encoding, as_preset
    from ..workflows.batch import batch_render

    preset = as_preset(args.preset)
    with _batch_client(args) as client:
        summary = batch_render(
            preset,
            args.inputs,
            args.output,
            args.format,
            client=client,
            force=args.force,
            method=args.method,
            size=args.size,
            fps=args.fps,
            encoding=Encoding(codec=args.codec, quality=args.quality),
            max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS,
            quiet=args.quiet,
            on_item=_batch_report,
        )
    return _batch_done(summary, args, f"batch {preset.name}")


def cmd_dataset(args) -> int:
    from ..rendering.pipeline import DEFAULT_MAX_PIXELS
    from ..workflows.dataset import make_dataset

    with _batch_client(args) as client:
        summary = make_dataset(
            args.presets,
            args.inputs,
            args.output,
            client=client,
            force=args.force,
            method=args.method,
            size=args.size,
            max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS,
            quiet=args.quiet,
            on_item=_batch_report,
        )
    return _batch_done(summary, args, "dataset")
