"""The project's error types.

A :class:`MotionfxError` is a *user* error: bad input, a bad preset, an unwritable output.
The CLI prints it as one line and exits with status 2; anything else is a bug and keeps its
traceback.
"""

from __future__ import annotations


class MotionfxError(Exception):
    """A user-facing error: its message is one sentence saying what, where and what is allowed.

    Examples
    --------
    Every user error is one; the CLI prints it on one line and exits with status 2:

    >>> from motionfx import InputError, MotionfxError, OutputError, PresetError
    >>> all(issubclass(e, MotionfxError) for e in (PresetError, InputError, OutputError))
    True
    """


class PresetError(MotionfxError, ValueError):
    """A preset file that cannot be loaded: malformed YAML, unknown key, bad value, ...

    Examples
    --------
    >>> from motionfx import MotionfxError, PresetError, load_preset
    >>> issubclass(PresetError, MotionfxError)
    True
    >>> load_preset("no-such.yaml")
    Traceback (most recent call last):
        ...
    motionfx.errors.PresetError: .../no-such.yaml: no such preset file
    """


class InputError(MotionfxError):
    """An input image or video that is missing, unreadable or out of the supported limits.

    Examples
    --------
    >>> from motionfx import InputError, MotionfxError, read_image
    >>> issubclass(InputError, MotionfxError)
    True
    >>> read_image("no-such.png")
    Traceback (most recent call last):
        ...
    motionfx.errors.InputError: no-such.png: no such file
    """


class OutputError(MotionfxError):
    """An output path that cannot be written, or has an unsupported extension.

    Examples
    --------
    >>> from motionfx import OutputError, MotionfxError
    >>> issubclass(OutputError, MotionfxError)
    True
    """


class EstimationError(MotionfxError):
    """Motion cannot be estimated from the given frames (for instance, no texture).

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx import EstimationError, MotionfxError, estimate_affine
    >>> issubclass(EstimationError, MotionfxError)
    True
    >>> flat = np.zeros((32, 32), np.float32)
    >>> estimate_affine(flat, flat)
    Traceback (most recent call last):
        ...
    motionfx.errors.EstimationError: f1 has no texture (its intensity is constant): ...
    """
