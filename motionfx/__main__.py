"""``python -m motionfx``: the same as the ``motionfx`` console script."""

from .cli import main

raise SystemExit(main())
