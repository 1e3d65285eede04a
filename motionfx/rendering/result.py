"""What :func:`motionfx.render` returns without an output: the frames, in memory, shown inline
in Jupyter (:class:`RenderResult`); contact sheets show themselves too
(:class:`motionfx.rendering.preview.Sheet`).

A render with no ``output`` writes nothing (no ``out/`` folder appears in the notebook's
folder): the frames are kept, within :data:`MAX_RESULT_BYTES`, and Jupyter displays them as
an inline H.264 video (``_repr_html_``), or the one frame as a PNG (``_repr_png_``).
"""

from __future__ import annotations

import base64
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from .. import io as media
from ..errors import OutputError

#: The most frame data (bytes) a render without an output keeps in memory: 2 GiB.
MAX_RESULT_BYTES = 2 * 1024**3

#: The largest inline video a notebook cell embeds (bytes of MP4); larger: its first frame.
MAX_INLINE_BYTES = 32 * 1024**2


def _png(image: np.ndarray) -> bytes:
    ok, data = cv2.imencode(".png", image)
    if not ok:  # pragma: no cover - OpenCV encodes every frame motionfx makes
        raise OutputError("the frame cannot be encoded as PNG")
    return data.tobytes()


@dataclass(frozen=True)
class RenderResult:
    """The frames of a render kept in memory (``render(..., output=None)``).

    Attributes
    ----------
    images : list of ndarray
        The frames, in the input's dtype and channels (OpenCV's BGR order).
    times : list of float
        Each frame's presentation time, seconds from the first.
    fps : float
        The nominal rate (a video input's, else the preset's or the ``fps`` asked).
    seconds : float
        How long the render took.
    notes : tuple of str
        What the user should know (e.g. that a video's audio was not kept).
    """

    images: list[np.ndarray]
    times: list[float]
    fps: float
    seconds: float
    notes: tuple[str, ...] = field(default=())
    output: None = None

    @property
    def frames(self) -> int:
        """The number of frames (as :class:`~motionfx.rendering.pipeline.RenderSummary`)."""
        return len(self.images)

    @property
    def size(self) -> tuple[int, int]:
        """(W, H) of the frames."""
        h, w = self.images[0].shape[:2]
        return w, h

    def __len__(self) -> int:
        return len(self.images)

    def __getitem__(self, index):
        return self.images[index]

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter(self.images)

    def __str__(self) -> str:
        w, h = self.size
        frames = "1 frame" if self.frames == 1 else f"{self.frames} frames"
        return f"{frames}, {w}x{h}, {self.seconds:.2f} s, in memory"

    def save(self, path, *, overwrite: bool = True, **options) -> Path:
        """Write the frames to ``path`` (any output :func:`motionfx.io.open_writer` takes,
        ``options`` passed on), with their times; returns the path."""
        with media.open_writer(path, self.fps, overwrite=overwrite, **options) as writer:
            for image, t in zip(self.images, self.times):
                writer.write(image, t)
        return Path(path)

    def to_mp4(self) -> bytes:
        """The frames as an H.264 .mp4 file's bytes (what the inline video plays)."""
        with tempfile.TemporaryDirectory(prefix="motionfx-show-") as folder:
            return self.save(Path(folder) / "show.mp4").read_bytes()

    def _repr_png_(self) -> bytes | None:
        return _png(self.images[0]) if len(self.images) == 1 else None

    def _repr_html_(self) -> str:
        if len(self.images) == 1:
            data = base64.b64encode(_png(self.images[0])).decode("ascii")
            return f'<img src="data:image/png;base64,{data}" alt="motionfx frame">'
        mp4 = self.to_mp4()
        if len(mp4) > MAX_INLINE_BYTES:
            data = base64.b64encode(_png(self.images[0])).decode("ascii")
            return (
                f'<img src="data:image/png;base64,{data}" alt="first frame"><p>{self}: the '
                f"video is over {MAX_INLINE_BYTES >> 20} MB; .save() it to watch it</p>"
            )
        data = base64.b64encode(mp4).decode("ascii")
        w, h = self.size
        return (
            f'<video width="{w}" height="{h}" controls autoplay loop muted playsinline '
            f'src="data:video/mp4;base64,{data}"></video>'
        )


def keep(frames: Iterator, fps: float, limit: int = MAX_RESULT_BYTES) -> tuple[list, list]:
    """The (image, time) pairs of ``frames`` gathered, refusing more than ``limit`` bytes."""
    images: list[np.ndarray] = []
    times: list[float] = []
    total = 0
    step = 1.0 / fps
    for k, (image, t) in enumerate(frames):
        total += image.nbytes
        if total > limit:
            raise OutputError(
                f"the frames of this render take more than {limit >> 20} MB in memory; give "
                "an output (a file, or '-') to stream them instead"
            )
        images.append(image)
        times.append(k * step if t is None else float(t))
    return images, times
