"""The project's error types.

A :class:`MotionfxError` is a *user* error: bad input, a bad preset, an unwritable output.
The CLI prints it as one line and exits with status 2; anything else is a bug and keeps its
traceback.
"""

from __future__ import annotations


class MotionfxError(Exception):
    """A user-facing error: its message is one sentence saying what, where and what is allowed."""


class PresetError(MotionfxError, ValueError):
    """A preset file that cannot be loaded: malformed YAML, unknown key, bad value, ..."""


class InputError(MotionfxError):
    """An input image or video that is missing, unreadable or out of the supported limits."""


class OutputError(MotionfxError):
    """An output path that cannot be written, or has an unsupported extension."""


class EstimationError(MotionfxError):
    """Motion cannot be estimated from the given frames (for instance, no texture)."""
