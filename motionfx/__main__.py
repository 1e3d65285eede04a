"""``python -m motionfx``: the same as the ``motionfx`` console script."""

from .cli.main import console

raise SystemExit(console())
