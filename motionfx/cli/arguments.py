"""The command line's argument types and the option groups several commands share (output
encoding, batch workers), so that each command's parser reads as a list of its flags."""

from __future__ import annotations

import argparse
import re
from typing import TYPE_CHECKING

from ..errors import MotionfxError

if TYPE_CHECKING:  # imported where a time is parsed: decimal and fractions cost every start
    from fractions import Fraction
from ..engine.options import METHODS as METHOD_NAMES  # the comparison's default, in tile order


def _output_options(p: argparse.ArgumentParser, top: bool) -> None:
    """-q and -v, accepted before and after the command's name; a command's own defaults are
    SUPPRESS so that they do not undo 'motionfx -q CMD'."""
    p.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        default=False if top else argparse.SUPPRESS,
        help="errors only: no progress bar, no messages",
    )
    p.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0 if top else argparse.SUPPRESS,
        help="more detail: which files were used",
    )


def _batch_options(p: argparse.ArgumentParser) -> None:
    """Where a batch runs, and what it redoes: batch and dataset."""
    p.add_argument(
        "--workers",
        type=_non_negative_int,
        metavar="N",
        help="local Dask worker processes, one thread each (default: one per core; "
        "0: in this process, no Dask)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="a running Dask scheduler, tcp://host:8786 (default: $MOTIONFX_SCHEDULER); its "
        "workers need motionfx and the same paths",
    )
    p.add_argument("--force", action="store_true", help="redo items that are complete")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return value


def _fps(text: str) -> float:
    """An argparse type: a frame rate from MIN_FPS to MAX_FPS (as a preset's ``fps``)."""
    from ..presets import MAX_FPS, MIN_FPS

    value = _positive_float(text)
    if not MIN_FPS <= value <= MAX_FPS:
        raise argparse.ArgumentTypeError(
            f"{text!r} is out of range (frames per second: {MIN_FPS:g} to {MAX_FPS:g})"
        )
    return value


def _whole_number(minimum: int):
    """An argparse type: a whole number of at least ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must be a whole number >= {minimum}")
        return value

    return parse


_positive_int, _non_negative_int = _whole_number(1), _whole_number(0)


def _shutter(text: str) -> float:
    from ..presets.camera import shutter_fraction

    try:
        return shutter_fraction(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _seconds(text: str) -> float:
    """Seconds: ``10`` or ``10s``, positive."""
    value = text[:-1] if text.endswith("s") else text
    try:
        seconds = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a time (10 or 10s)") from None
    if not 0 < seconds < float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive time")
    return seconds


_CLOCK = re.compile(r"(?:([0-9]+):)?([0-9]{1,2}):([0-9]{1,2}(?:\.[0-9]*)?)")
_SECONDS = re.compile(r"([0-9]+(?:\.[0-9]*)?|\.[0-9]+)(s|ms|us)?")


def _time(text: str) -> Fraction:
    """A time as FFmpeg writes one (its ``-ss``, ``-t``, ``-to``): ``[HH:]MM:SS[.m...]`` or
    seconds ``S[.m...]`` with an optional ``s``, ``ms`` or ``us`` unit; 0 or more.

    Examples
    --------
    >>> from motionfx.cli.arguments import _time
    >>> [float(_time(t)) for t in ("1.5", "01:02.5", "1:00:00", "250ms", "40000us")]
    [1.5, 62.5, 3600.0, 0.25, 0.04]
    """
    from fractions import Fraction

    clock, plain = _CLOCK.fullmatch(text), _SECONDS.fullmatch(text)
    if clock is not None:
        hours, minutes, seconds = clock.groups()
        if int(minutes) >= 60 or float(seconds) >= 60:
            raise argparse.ArgumentTypeError(f"{text!r}: minutes and seconds must be under 60")
        return int(hours or 0) * 3600 + int(minutes) * 60 + Fraction(seconds)
    if plain is not None:
        unit = {None: Fraction(1), "s": Fraction(1), "ms": Fraction(1, 1000)}
        return Fraction(plain[1]) * unit.get(plain[2], Fraction(1, 1_000_000))
    raise argparse.ArgumentTypeError(
        f"{text!r} is not a time: [HH:]MM:SS[.m...] or seconds (1.5, 250ms), as FFmpeg's"
    )


def _size(text: str) -> tuple[int, int]:
    from ..rendering.pipeline import parse_size

    try:
        return parse_size(text)
    except MotionfxError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _methods(text: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    twice = sorted({name for i, name in enumerate(names) if name in names[:i]})
    if twice:
        raise argparse.ArgumentTypeError(f"{twice[0]!r} is given twice; each method is one tile")
    bad = [name for name in names if name not in METHOD_NAMES]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown method {bad[0]!r}; allowed: {', '.join(METHOD_NAMES)}"
            if bad
            else f"give at least one of {', '.join(METHOD_NAMES)}"
        )
    return names


def _camera_options(p) -> None:
    """The flags of camera moves (issue 21) that override a preset's fields."""
    p.add_argument(
        "--blur",
        choices=("from-input", "shutter"),
        help="from-input: the paper's (each frame filtered from the input); shutter: "
        "each frame's own motion while the shutter is open",
    )
    p.add_argument(
        "--shutter",
        type=_shutter,
        metavar="ANGLE",
        help="shutter angle in degrees, 0-360 (180: half the frame interval), or a "
        "fraction: 1/2, 50%%",
    )
    p.add_argument(
        "--duration",
        type=_seconds,
        metavar="SECONDS",
        help="exactly SECONDS x fps frames (10 or 10s); the last keyframe is held",
    )
    p.add_argument("--repeat", type=_positive_int, metavar="N", help="play the schedule N times")


def add_max_pixels(p) -> None:
    """``--max-pixels``, every command that reads an input."""
    p.add_argument(
        "--max-pixels",
        type=_positive_int,
        default=None,
        metavar="N",
        help="largest input frame accepted, in pixels (default 50000000)",
    )


class _Unnamed:
    """Takes the arguments of a command the command line does not name: such a command is
    listed (``motionfx --help``) but never parsed, so neither its parser nor its flags need be
    built (all sixteen commands' took 17-26 ms of every start, ``--version`` included)."""

    def add_argument(self, *args, **kwargs) -> None:
        pass

    def add_mutually_exclusive_group(self, *args, **kwargs) -> _Unnamed:
        return self


class _Commands:
    """The subparsers action, handing out real parsers only for the commands in ``wanted``
    (None: every command). Another command is only listed: its name and help go where
    argparse's ``add_parser`` puts them (its choices and their help lines), with no parser
    behind it, since argparse only looks a parser up for the command it runs."""

    def __init__(self, action, wanted: set[str] | None):
        self._action, self._wanted = action, wanted
        self.choices = action.choices
        self._listed = hasattr(action, "_choices_actions") and hasattr(
            action, "_ChoicesPseudoAction"
        )

    def add_parser(self, name: str, **kwargs):
        if self._wanted is None or name in self._wanted or not self._listed:
            parser = self._action.add_parser(name, **kwargs)
            return parser if self._wanted is None or name in self._wanted else _Unnamed()
        self.choices[name] = None
        if "help" in kwargs:
            line = self._action._ChoicesPseudoAction(name, (), kwargs["help"])
            self._action._choices_actions.append(line)
        return _Unnamed()
