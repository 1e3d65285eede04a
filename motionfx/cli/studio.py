"""``motionfx studio``: author a preset live in the browser (the optional extra ``studio``)."""

from __future__ import annotations

import sys
import threading
from pathlib import Path

from ..errors import InputError, MotionfxError
from .plumbing import _log

#: What the extra brings; without it the command says how to install it, in one line.
STUDIO_MODULES = ("starlette", "uvicorn", "ruamel.yaml")


def add_studio_parser(sub) -> None:
    """The sub-parser of ``motionfx studio`` (called by :func:`motionfx.cli.main.build_parser`)."""
    from .arguments import _non_negative_int

    p = sub.add_parser("studio", help="author a preset live in the browser (extra: studio)")
    p.add_argument("preset", nargs="?", help="a preset name or YAML file (default: a starter)")
    p.add_argument("-i", "--input", metavar="IMAGE", help="the image to preview on")
    p.add_argument("-o", "--out", default="out", metavar="DIR", help="renders go here (./out)")
    p.add_argument(
        "--port", type=_non_negative_int, default=0, help="port on 127.0.0.1 (default: a free one)"
    )
    p.add_argument("--open", action="store_true", help="open the page in the web browser")


def _missing() -> list[str]:
    missing = []
    for name in STUDIO_MODULES:
        try:
            import importlib.util

            found = importlib.util.find_spec(name) is not None
        except ModuleNotFoundError:  # a missing parent package (ruamel)
            found = False
        if not found:
            missing.append(name)
    return missing


def cmd_studio(args) -> int:
    missing = _missing()
    if missing:
        raise MotionfxError(
            f"motionfx studio needs {', '.join(missing)}: pip install 'motionfx[studio]'"
        )
    from ..presets import PRESETS_DIR, resolve_preset
    from ..presets.starter import DEFAULT_SOURCE, starter_text
    from ..studio.document import StudioDocument
    from ..studio.server import Studio, bind, serve, url

    if args.preset is None:
        document = StudioDocument.from_text(starter_text("untitled"))
        path = None
        sample = None if args.input else resolve_preset(DEFAULT_SOURCE).sample
        bundled = False
    else:
        preset = resolve_preset(args.preset, check_sample=args.input is None)
        path = preset.path
        document = StudioDocument.read(path)
        document.path = path
        sample = preset.sample
        bundled = PRESETS_DIR in path.resolve().parents
    image = Path(args.input) if args.input else sample
    if image is None:
        raise InputError("motionfx studio without a preset needs an image: -i IMAGE")
    out_dir = Path(args.out).resolve()
    studio = Studio(document, image.resolve(), out_dir, bundled=bundled)
    sock = bind(args.port)
    studio.port = sock.getsockname()[1]
    address = url(studio)

    def ready() -> None:
        from ..engine.green import warmup

        # the kernels loaded (or compiled, once per machine) while the page opens
        threading.Thread(target=warmup, daemon=True).start()
        print(f"motionfx studio: {address}", flush=True)
        if args.open:
            import webbrowser

            webbrowser.open(address)

    _log.debug(f"studio on {path or 'a new preset'}, image {image}, output folder {out_dir}")
    serve(studio, sock, ready)
    sys.stdout.flush()
    return 0
