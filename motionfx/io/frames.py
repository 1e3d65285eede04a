"""A folder of numbered PNG frames, ``frame_00000.png``, ``frame_00001.png``, ... (16-bit and
alpha kept), written into a temporary folder beside the target and swapped in at close.

Frames are compressed and written on a small thread pool (zlib in OpenCV releases the GIL),
one per CPU, at most a few frames in flight: the caller computes the next frame meanwhile.
"""

from __future__ import annotations

import os
import re
import tempfile
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np

from ..errors import OutputError
from .atomic import swap_directory, temp_prefix
from .native import reason
from .writer import FrameWriter

FRAME_NAME = "frame_{:05d}.png"
FRAME_RE = re.compile(r"frame_\d{5,}\.png")
#: zlib level of PNG frames unless asked: 1 is about 3× faster to write than OpenCV's default
#: 3 for a few percent more bytes (benchmarks/README.md).
DEFAULT_COMPRESSION = 1


def _pool_size() -> int:
    """One encoding thread per CPU this process may run on, 1 to 8."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    return max(1, min(8, cpus))


class PngFramesWriter(FrameWriter):
    """Numbered PNG frames in a directory (the target), replaced as a whole at close."""

    keeps_depth = True
    directory = True

    def __init__(
        self,
        path: Path,
        kind: str,
        fps: float,
        overwrite: bool,
        *,
        compression_level: int | None = None,
    ) -> None:
        level = DEFAULT_COMPRESSION if compression_level is None else compression_level
        self._params = [cv2.IMWRITE_PNG_COMPRESSION, level]
        self._threads = _pool_size()
        self._pool: ThreadPoolExecutor | None = None
        self._pending: deque[Future[None]] = deque()
        super().__init__(path, kind, fps, overwrite)

    def _create_temp(self) -> None:
        self._staging.folder = tempfile.mkdtemp(
            prefix=temp_prefix(self._target), suffix="tmp", dir=self._target.parent
        )

    def _check_existing(self) -> None:
        """An existing frame directory may only be replaced if it holds nothing but frames."""
        try:
            entries = list(os.scandir(self._target))
        except OSError as err:
            raise OutputError(f"{self.path}: cannot list the directory: {reason(err)}") from None
        if entries and not self.overwrite:
            raise OutputError(f"{self.path}: already holds files and overwrite is off (no-clobber)")
        # A frame is a regular file with a frame's name: a folder or link named like one is
        # the user's (checked by type, not by name alone).
        others = sorted(
            e.name
            for e in entries
            if not (FRAME_RE.fullmatch(e.name) and e.is_file(follow_symlinks=False))
        )
        if others:
            raise OutputError(
                f"{self.path}: holds files that are not PNG frames (e.g. '{others[0]}'); "
                "give an empty or new directory"
            )

    def _encode(self, frame: np.ndarray, t: Fraction) -> None:
        if self._pool is None:
            self._pool = ThreadPoolExecutor(self._threads, thread_name_prefix="motionfx-png")
        while len(self._pending) >= 2 * self._threads:  # bounded: a few frames in memory
            self._pending.popleft().result()
        while self._pending and self._pending[0].done():  # an error shows at the next frame
            self._pending.popleft().result()
        index = self.frames_written
        target = Path(self._temp_folder) / FRAME_NAME.format(index)
        # a copy: the caller may reuse its array once write() returns
        self._pending.append(self._pool.submit(self._save, frame.copy(), target, index))

    def _save(self, frame: np.ndarray, target: Path, index: int) -> None:
        ok, buf = cv2.imencode(".png", frame, self._params)
        if not ok:  # only for arrays png_frame lets through by mistake
            raise ValueError(f"cannot encode a {frame.dtype} frame of shape {frame.shape} as PNG")
        try:
            target.write_bytes(buf.tobytes())
        except OSError as err:
            raise OutputError(f"{self.path}: cannot write frame {index}: {reason(err)}") from None

    def _drain(self) -> None:
        """Wait for every frame in flight; raise the first error."""
        try:
            while self._pending:
                self._pending.popleft().result()
        finally:
            for future in self._pending:
                future.cancel()
            self._pending.clear()
            if self._pool is not None:
                self._pool.shutdown(wait=True)
                self._pool = None

    def abort(self) -> None:
        try:
            self._drain()  # no thread writes into the folder once it is removed
        except Exception:
            pass
        super().abort()

    def _finish(self) -> None:
        self._drain()
        swap_directory(self._temp_folder, self._target, self.path, self._check_existing)
        self._staging.folder = None
        self._staging.created = []
