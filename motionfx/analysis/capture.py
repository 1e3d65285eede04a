"""Motion from footage: a clip's camera motion captured as the flows of a preset.

Between consecutive frames, corners (``cv2.goodFeaturesToTrack``) are tracked with pyramidal
Lucas-Kanade (``cv2.calcOpticalFlowPyrLK``), kept when the track comes back to within 0.5 px
of its start (forward-backward check), and a motion model is fitted to them robustly: the
inliers of ``cv2.estimateAffine2D`` (RANSAC, 1 px) are fitted by least squares under the
model's constraints, twice, the second time on the points within 1 px of the first fit. So a
moving object that covers part of the frame does not drag the camera estimate.

**Accumulation.** Every frame of a preset is filtered from the still (the paper's model), so
the captured path is the map from the still (the first captured frame) to each frame. With
``T_k`` the map from frame k−1 to frame k (homogeneous 3×3, pixel coordinates: column right,
row down), the path is the *composition* ``A_k = T_k · A_{k−1}``, ``A_0 = I`` — not a sum of
parameters. The models are closed under composition: translation (c' = c + t), zoom
(c' = s·c + t, one scale), separable (c' = a·c + b, r' = d·r + e: the preset's two 1D flows),
affine (the general 2×3 map). A_k's diagonal part is the frame's flows: along x
U(x) = u0 + u1·x with u0 = b and u1 = a − 1 (eq. 6 and the matching operator of eq. 8:
content at c in the still is at u0 + (1 + u1)·c in frame k), along rows the same, turned into
the paper's y-up V(y) = v0 + v2·y by :meth:`~motionfx.engine.flow.Flow1D.reversed`.

A pair whose fit fails (too few tracks or inliers) is said in one line and *held*: its step
is the last good step (a camera move goes on through a dropped frame instead of stopping), and
the frame after it is fitted against the frame before it, so that the hold leaves no drift.
A pair that matches neither way while the frames after it match each other is a cut: the
capture is refused, naming its time and the ranges of the shots.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np

from ..engine.flow import Flow1D
from ..errors import EstimationError, InputError, OutputError
from ..io import open_sequence, open_video, write_image
from ..io.atomic import write_file
from ..io.formats import DEFAULT_MAX_PIXELS, IMAGE_EXTENSIONS
from ..presets import FrameFlow, Preset, load_preset
from ..presets.fields import MAX_FRAMES
from ..presets.loading import MAX_FILE_BYTES
from ..presets.schedule import _tween_flow

#: The motion models, fewest parameters first.
MODELS = ("translation", "zoom", "separable", "affine")
#: The longest side frames are tracked at (larger frames are tracked on a reduced copy; the
#: path is scaled back to the clip's pixels).
TRACK_SIDE = 640
#: The frame rate of an image sequence when none is given (FFmpeg's image2 default).
SEQUENCE_FPS = 25.0
#: How far (px, at the frame corners) the written keyframes and their tweens may depart from
#: the captured path; keyframes are dropped where a tween stays within it.
KEYFRAME_TOLERANCE = 0.05
_MIN_TRACKS = 12
#: The longest tween written (frames): bounds the search for keyframes, O(n·this²) at worst.
_MAX_TWEEN = 120
_MIN_INLIER_FRACTION = 0.3
_RANSAC_PX = 1.0
_FB_PX = 0.5


@dataclass(frozen=True)
class FrameFit:
    """The fit of one step of the path (frame ``index − 1`` to ``index``).

    Attributes
    ----------
    index : int
        The clip's frame (0 is the still, which has no fit).
    time : float
        Its time in seconds from the first captured frame.
    tracked : int
        Corners tracked both ways to within 0.5 px.
    inliers : int
        Tracks within 1 px of the fitted model.
    residual : float
        RMS distance (px, tracking resolution scaled to the clip) of the inliers to the model.
    held : bool
        True when the fit failed and the last good step was held.
    """

    index: int
    time: float
    tracked: int
    inliers: int
    residual: float
    held: bool = False

    @property
    def inlier_fraction(self) -> float:
        """inliers / tracked (0 when nothing was tracked)."""
        return self.inliers / self.tracked if self.tracked else 0.0


@dataclass
class Capture:
    """A captured camera path (made by :func:`capture`).

    Attributes
    ----------
    matrices : ndarray
        (N, 3, 3) maps from the still to output frame k, in the clip's pixel coordinates
        (column right, row down, pixel centres at integers), sampled at k / ``fps`` s, after
        smoothing and scaling; ``matrices[0]`` is the identity.
    size : (int, int)
        The clip's (W, H) as displayed (rotation applied): the preset's ``reference_size``.
    fps : float
        Frame rate of the path (the clip's, or the one asked for).
    model : str
        One of :data:`MODELS`.
    fits : list of FrameFit
        One per step of the clip's own frames, before resampling.
    still : ndarray
        The first captured frame (BGR uint8): the preset's default sample.
    source : Path
    notes : list of str
        One-line remarks (held frames, a variable frame rate resampled).

    Examples
    --------
    A path is a list of maps from the still; its flows are those a preset holds:

    >>> import numpy as np
    >>> from pathlib import Path
    >>> from motionfx import Capture
    >>> zoom = np.array([[1.1, 0, -6.4], [0, 1.1, -4.8], [0, 0, 1]])   # 1.1x about (64, 48)
    >>> path = Capture(np.stack([np.eye(3), zoom]), (128, 97), 12.0, "zoom", [],
    ...                np.zeros((97, 128, 3), np.uint8), Path("clip.mp4"))
    >>> x, y = path.flows()[1]
    >>> round(x.fixed_point, 6), round(y.fixed_point, 6)   # y up: row 48 of 97 is y = 48
    (64.0, 48.0)
    """

    matrices: np.ndarray
    size: tuple[int, int]
    fps: float
    model: str
    fits: list[FrameFit]
    still: np.ndarray
    source: Path
    notes: list[str] = field(default_factory=list)

    def flows(self) -> list[tuple[Flow1D, Flow1D]]:
        """The (x, y) flows of each output frame, y in the paper's y-up frame (module notes).

        Raises
        ------
        EstimationError
            If a frame's scale is outside what a flow allows (u1 in (2 − 2√2, 2): the path
            zooms out below 0.17× or in beyond 3× of the still), or the model is ``affine``
            (its maps are in :attr:`matrices`; presets cannot hold rotation yet).
        """
        if self.model == "affine":  # its rotation and shear have no 1D flows to go in
            raise EstimationError(_AFFINE_NEEDS)
        height = self.size[1]
        out = []
        for k, m in enumerate(self.matrices):
            try:
                x = Flow1D(m[0, 2] + 0.0, m[0, 0] - 1.0 + 0.0)
                rows = Flow1D(m[1, 2] + 0.0, m[1, 1] - 1.0 + 0.0)
            except ValueError as err:
                raise EstimationError(
                    f"{self.source}: frame {k} ({k / self.fps:.2f} s): the captured zoom "
                    f"({m[0, 0]:.3g}×, {m[1, 1]:.3g}×) has no flow: {err}; capture a shorter "
                    "--range or tame it with --scale"
                ) from None
            out.append((x, rows.reversed(height)))
        return out

    def schedule(self) -> list[FrameFlow]:
        """The path as a schedule: one :class:`~motionfx.presets.FrameFlow` per output frame."""
        return [FrameFlow(x, y, k, k, k / self.fps) for k, (x, y) in enumerate(self.flows())]

    def to_json(self) -> dict:
        """The capture's figures: per step of the clip, the fit's residual and inliers."""
        return {
            "source": str(self.source),
            "model": self.model,
            "reference_size": list(self.size),
            "fps": self.fps,
            "frames": len(self.matrices),
            "held": [f.index for f in self.fits if f.held],
            "fits": [
                {
                    "frame": f.index,
                    "time": round(f.time, 6),
                    "tracked": f.tracked,
                    "inliers": f.inliers,
                    "inlier_fraction": round(f.inlier_fraction, 4),
                    "residual_px": round(f.residual, 4),
                    "held": f.held,
                }
                for f in self.fits
            ],
            "notes": list(self.notes),
        }

    def preset_text(self, name: str, sample: str, method: str | None = None) -> str:
        """The preset document (YAML) of the path: keyframes where a tween departs from the
        path by more than :data:`KEYFRAME_TOLERANCE` px at the corners, the rest tweened."""
        if self.model == "affine":
            raise EstimationError(_AFFINE_NEEDS)
        flows = self.flows()
        keys = _keyframes(flows, self.size)
        lines = [
            f"# Captured by 'motionfx capture' from {_comment(self.source.name)}: the camera",
            f"# path of {len(flows)} frames ({self.model} model), each relative to the still.",
            f"name: {name}",
            "description: >-",
            f"  Camera motion captured from {_comment(self.source.name)} ({self.model} model,",
            f"  {len(flows)} frames at {self.fps:g} fps).",
            f"sample: {_quoted(sample)}",
            f"reference_size: [{self.size[0]}, {self.size[1]}]",
            f"fps: {self.fps:.6g}",
            "loop: none",
            *([f"method: {method}"] if method else []),
            "frames:",
        ]
        for i, k in enumerate(keys):
            x, y = flows[k]
            tween = (keys[i + 1] - k - 1) if i + 1 < len(keys) else 0
            entry = (
                f"  - x: {{u0: {_num(x.u0, 4)}, u1: {_num(x.u1, 8)}}}\n"
                f"    y: {{v0: {_num(y.u0, 4)}, v2: {_num(y.u1, 8)}}}"
            )
            if tween:
                entry += f"\n    tween: {tween}"
            lines.append(entry)
        text = "\n".join(lines) + "\n"
        if len(text.encode()) > MAX_FILE_BYTES:
            raise EstimationError(
                f"{self.source}: the captured path needs {len(keys)} keyframes "
                f"({len(text.encode())} bytes), over a preset's {MAX_FILE_BYTES} bytes; "
                "capture a shorter --range or smooth it (--smooth)"
            )
        return text

    def write(
        self,
        output: str | os.PathLike,
        *,
        sample: str | os.PathLike | None = None,
        overwrite: bool = False,
        method: str | None = None,
    ) -> Preset:
        """Write the preset (and, without ``sample``, the still beside it as
        ``NAME.still.png``), check it reads back as the path, and return it loaded.
        ``method`` is the preset's (default: the loader's, green).

        Raises
        ------
        OutputError
            An output not ending in .yaml/.yml, or an existing one without ``overwrite``
            (nothing written).
        EstimationError
            A path that no preset can hold (see :meth:`flows`, :meth:`preset_text`).
        """
        path = Path(output)
        if path.suffix.lower() not in (".yaml", ".yml"):
            raise OutputError(f"{path}: a preset file ends in .yaml (or .yml)")
        if not overwrite and os.path.lexists(path):
            raise OutputError(f"{path}: already exists; not replaced (--force replaces it)")
        still_path = None
        if sample is None:
            still_path = path.with_name(path.stem + ".still.png")
            if not overwrite and os.path.lexists(still_path):
                raise OutputError(
                    f"{still_path}: already exists; not replaced (--force replaces it)"
                )
            sample_text = still_path.name
        else:
            sample_path = Path(sample)
            if not sample_path.is_file():
                raise InputError(f"{sample_path}: no such image file (--sample)")
            sample_text = os.path.relpath(sample_path.resolve(), path.resolve().parent)
        text = self.preset_text(_preset_name(path.stem), sample_text, method)
        _check_text(text, path, self)  # before anything is written
        if still_path is not None:
            write_image(still_path, self.still, overwrite=overwrite)
        try:
            write_file(path, text.encode("utf-8"), overwrite=overwrite)
        except BaseException:
            if still_path is not None:
                still_path.unlink(missing_ok=True)
            raise
        return load_preset(path)


_AFFINE_NEEDS = (
    "--model affine needs rotation and shear keyframes in presets (the 2D affine motion of "
    "issue 22), which this version does not have; use --model separable"
)


def _comment(text: str) -> str:
    return re.sub(r"[^\w.,+@()\- ]", "_", text)[:80]


def _quoted(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _num(value: float, digits: int) -> str:
    text = f"{value:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _preset_name(stem: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_-]+", "-", stem).strip("-")
    return name[:64] or "captured"


def _corners(size: tuple[int, int]) -> np.ndarray:
    w, h = size
    return np.array([[0.0, 0.0], [w - 1.0, 0.0], [0.0, h - 1.0], [w - 1.0, h - 1.0]])


def _flow_corners(x: Flow1D | None, y: Flow1D | None, size: tuple[int, int]) -> np.ndarray:
    """Where the still's corners are in a frame with these flows, in the paper's frame."""
    c = _corners(size)
    px = c[:, 0] if x is None else x.u0 + (1.0 + x.u1) * c[:, 0]
    py = c[:, 1] if y is None else y.u0 + (1.0 + y.u1) * c[:, 1]
    return np.stack([px, py], axis=1)


def _edges(flow: Flow1D | None, n: int) -> tuple[float, float]:
    """Where the axis' first and last samples go under ``flow`` (plain floats: the keyframe
    search evaluates this for every tweened frame of every candidate)."""
    if flow is None:
        return 0.0, n - 1.0
    return flow.u0, flow.u0 + (1.0 + flow.u1) * (n - 1)


def _keyframes(flows: list[tuple[Flow1D, Flow1D]], size) -> list[int]:
    """Greedy: from each keyframe, the furthest next keyframe (at most :data:`_MAX_TWEEN`
    frames on) whose tween (the schedule's own rule,
    :func:`motionfx.presets.schedule._tween_flow`) keeps every frame in between within
    :data:`KEYFRAME_TOLERANCE` px of the path at the frame's edges (hence its corners)."""
    n = len(flows)
    width, height = size
    target = [_edges(x, width) + _edges(y, height) for x, y in flows]

    def holds(k: int, j: int) -> bool:
        for i in range(k + 1, j):
            t = (i - k) / (j - k)
            got = _edges(_tween_flow(flows[k][0], flows[j][0], t), width) + _edges(
                _tween_flow(flows[k][1], flows[j][1], t), height
            )
            if max(abs(a - b) for a, b in zip(got, target[i])) > KEYFRAME_TOLERANCE:
                return False
        return True

    keys = [0]
    k = 0
    while k < n - 1:
        # galloping, then bisection: O(L log L) checks a keyframe; every segment kept is
        # checked frame by frame, so the result holds whatever the search skipped
        last = min(n - 1, k + 1 + _MAX_TWEEN)
        good, step = k + 1, 1
        while good < last and holds(k, min(last, good + step)):
            good = min(last, good + step)
            step *= 2
        bad = min(last, good + step)
        while bad - good > 1 and good < last:
            mid = (good + bad) // 2
            if holds(k, mid):
                good = mid
            else:
                bad = mid
        keys.append(good)
        k = good
    return keys


def _check_text(text: str, path: Path, cap: Capture) -> None:
    """The document loads and its schedule follows the path (keyframes, tweens, rounding)."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        probe = Path(folder) / "probe.yaml"
        probe.write_text(text, encoding="utf-8")
        preset = load_preset(probe, check_sample=False)
    frames = preset.schedule()
    flows = cap.flows()
    if len(frames) != len(flows):
        raise AssertionError(f"{path}: {len(frames)} frames written for {len(flows)}")
    worst = max(
        float(np.abs(_flow_corners(f.x, f.y, cap.size) - _flow_corners(x, y, cap.size)).max())
        for f, (x, y) in zip(frames, flows)
    )
    if worst > KEYFRAME_TOLERANCE + 0.01:
        raise AssertionError(f"{path}: the written schedule departs {worst:.3f} px from the path")


# --- reading -------------------------------------------------------------------------------


def parse_range(text: str) -> tuple[float, float | None]:
    """``START-END`` in seconds (``2-5.5``; ``2-`` to the end; ``-3`` from the start).

    Examples
    --------
    >>> parse_range("1.5-4"), parse_range("2-"), parse_range("-3")
    ((1.5, 4.0), (2.0, None), (0.0, 3.0))
    """
    m = re.fullmatch(r"\s*(\d+(?:\.\d*)?|\.\d+)?\s*-\s*(\d+(?:\.\d*)?|\.\d+)?\s*", str(text))
    if m is None or (m[1] is None and m[2] is None):
        raise InputError(f"--range {text!r}: give START-END in seconds, e.g. 1.5-4 (or 2-, -3)")
    start = float(m[1]) if m[1] is not None else 0.0
    end = float(m[2]) if m[2] is not None else None
    if end is not None and end <= start:
        raise InputError(f"--range {text!r}: the end must be after the start")
    return start, end


def _frames(
    clip: Path, fps: float | None, span: tuple[float, float | None], max_pixels: int | None
) -> tuple[Iterator[tuple[np.ndarray, float]], tuple[int, int], float | None, list[str]]:
    """(BGR frame, time from the range's start) pairs, the size, the clip's fps, notes."""
    notes: list[str] = []
    is_sequence = clip.is_dir() or "%" in clip.name or clip.suffix.lower() in IMAGE_EXTENSIONS
    if is_sequence:
        if clip.suffix.lower() in IMAGE_EXTENSIONS and "%" not in clip.name:
            raise InputError(
                f"{clip}: is one image; capture needs a video or an image sequence (a folder "
                "of frames or a pattern such as frames/img%05d.png)"
            )
        reader = open_sequence(clip, max_pixels)
        rate = fps or SEQUENCE_FPS

        def timed_seq() -> Iterator[tuple[np.ndarray, Fraction]]:
            for k, (image, _) in enumerate(reader.timed()):
                yield image, Fraction(k) / Fraction(rate).limit_denominator(1_000_000)

        timed = timed_seq()
        clip_fps: float | None = rate
    else:
        video = open_video(clip, max_pixels)
        timed = video.timed()
        clip_fps = video.fps
        reader = video  # type: ignore[assignment]  # both have size and close()
    start, end = span

    def gen() -> Iterator[tuple[np.ndarray, float]]:
        first = None
        try:
            for image, t in timed:
                seconds = float(t)
                if seconds + 1e-9 < start:
                    continue
                if end is not None and seconds > end + 1e-9:
                    break
                if first is None:
                    first = seconds
                yield _bgr8(image), seconds - first
        finally:
            reader.close()

    return gen(), reader.size, clip_fps, notes


def _bgr8(image: np.ndarray) -> np.ndarray:
    if image.dtype == np.uint16:
        image = (image // 257).astype(np.uint8)
    elif image.dtype.kind == "f":
        image = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    if image.ndim == 2:
        return cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    if image.shape[2] == 4:
        return image[..., :3].copy()
    return image


# --- fitting -------------------------------------------------------------------------------


def _fit(model: str, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Least-squares 3×3 map q ≈ M·p under the model's constraints."""
    m = np.eye(3)
    if model == "translation":
        m[:2, 2] = (q - p).mean(axis=0)
    elif model == "zoom":
        n = len(p)
        a = np.zeros((2 * n, 3))
        a[:n, 0], a[:n, 1] = p[:, 0], 1.0
        a[n:, 0], a[n:, 2] = p[:, 1], 1.0
        s, tx, ty = np.linalg.lstsq(a, np.concatenate([q[:, 0], q[:, 1]]), rcond=None)[0]
        m[0, 0] = m[1, 1] = s
        m[0, 2], m[1, 2] = tx, ty
    elif model == "separable":
        for axis in (0, 1):
            a = np.stack([p[:, axis], np.ones(len(p))], axis=1)
            m[axis, axis], m[axis, 2] = np.linalg.lstsq(a, q[:, axis], rcond=None)[0]
    else:
        a = np.concatenate([p, np.ones((len(p), 1))], axis=1)
        m[:2] = np.linalg.lstsq(a, q, rcond=None)[0].T
    return m


def _apply(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    return p @ m[:2, :2].T + m[:2, 2]


@dataclass(frozen=True)
class _PairFit:
    matrix: np.ndarray | None  # None: the fit failed
    tracked: int
    inliers: int
    residual: float


def _corners_of(gray: np.ndarray) -> np.ndarray | None:
    h, w = gray.shape
    return cv2.goodFeaturesToTrack(
        gray, maxCorners=500, qualityLevel=0.01, minDistance=max(3, min(w, h) // 40), blockSize=7
    )


def _track(
    prev: np.ndarray, cur: np.ndarray, model: str, corners: np.ndarray | None = None
) -> _PairFit:
    """The model's map from gray frame ``prev`` to ``cur`` (tracking resolution), from the
    given corners of ``prev`` or its own."""
    if corners is None:
        corners = _corners_of(prev)
    if corners is None or len(corners) < _MIN_TRACKS:
        return _PairFit(None, 0 if corners is None else len(corners), 0, math.nan)
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01)
    nxt, st, _ = cv2.calcOpticalFlowPyrLK(
        prev, cur, corners, None, winSize=(21, 21), maxLevel=3, criteria=criteria
    )
    back, st2, _ = cv2.calcOpticalFlowPyrLK(
        cur, prev, nxt, None, winSize=(21, 21), maxLevel=3, criteria=criteria
    )
    good = (
        (st.ravel() == 1)
        & (st2.ravel() == 1)
        & (np.linalg.norm((back - corners).reshape(-1, 2), axis=1) < _FB_PX)
    )
    p = corners.reshape(-1, 2)[good].astype(np.float64)
    q = nxt.reshape(-1, 2)[good].astype(np.float64)
    tracked = len(p)
    if tracked < _MIN_TRACKS:
        return _PairFit(None, tracked, 0, math.nan)
    cv2.setRNGSeed(tracked)  # RANSAC's samples: the same clip gives the same path
    general, mask = cv2.estimateAffine2D(
        p,
        q,
        method=cv2.RANSAC,
        ransacReprojThreshold=_RANSAC_PX,
        maxIters=2000,
        confidence=0.999,
        refineIters=10,
    )
    if general is None or mask is None or int(mask.sum()) < _MIN_TRACKS:
        return _PairFit(None, tracked, 0 if mask is None else int(mask.sum()), math.nan)
    inl = mask.ravel().astype(bool)
    m = _fit(model, p[inl], q[inl])
    for _ in range(2):
        err = np.linalg.norm(_apply(m, p) - q, axis=1)
        inl = err < _RANSAC_PX
        if inl.sum() < _MIN_TRACKS:
            break
        m = _fit(model, p[inl], q[inl])
    err = np.linalg.norm(_apply(m, p) - q, axis=1)
    inl = err < _RANSAC_PX
    count = int(inl.sum())
    residual = float(np.sqrt(np.mean(err[inl] ** 2))) if count else math.nan
    if count < _MIN_TRACKS or count < _MIN_INLIER_FRACTION * tracked:
        return _PairFit(None, tracked, count, residual)
    return _PairFit(m, tracked, count, residual)


# --- the path ------------------------------------------------------------------------------


def capture(
    clip: str | os.PathLike,
    *,
    model: str = "zoom",
    smooth: float = 0.0,
    scale: float = 1.0,
    time_range: tuple[float, float | None] = (0.0, None),
    fps: float | None = None,
    max_pixels: int | None = DEFAULT_MAX_PIXELS,
    on_note=None,
) -> Capture:
    """Capture a clip's camera motion as a path of flows relative to its first frame.

    Parameters
    ----------
    clip : str or path-like
        A video (any FFmpeg input; its rotation applied) or an image sequence (a folder of
        frames or a ``%05d`` pattern).
    model : {'translation', 'zoom', 'separable', 'affine'}, optional
        What the camera may do between two frames (module notes). Default ``zoom``: a pan and
        a zoom, one scale for both axes (what a camera does without rolling); ``separable``
        gives each axis its own scale, the full freedom of the preset's two 1D flows (eq. 6).
    smooth : float, optional
        Seconds: the standard deviation of a Gaussian (zero-phase: no lag) over the path's
        parameters, for a stabilised camera move; 0 (default) keeps the shake.
    scale : float, optional
        Exaggerate (> 1) or tame (< 1) the motion: each frame's map A becomes A^scale (the
        matrix power: offsets and fixed points kept, zooms raised to the power).
    time_range : (float, float or None), optional
        Seconds of the clip to capture, (start, end); end None: to the end.
    fps : float, optional
        Frame rate of the path. Default: the clip's (25 for an image sequence). A variable
        frame rate clip, or another ``fps``, is resampled: the path at k/fps s is interpolated
        between the frames around it.
    max_pixels : int, optional
        Refuse frames larger than this.
    on_note : callable, optional
        Called with each one-line note as it arises (held frames, resampling).

    Returns
    -------
    Capture
        ``matrices``, ``fits``, ``flows()``, ``schedule()``, ``write(path)``.

    Raises
    ------
    InputError
        Not a video or sequence, audio only, fewer than two frames, no texture to track, a
        cut (its time and the ranges of the shots are named), a bad option.
    EstimationError
        Most frames could not be fitted.

    Examples
    --------
    A clip panning 1.5 px per frame to the right, captured back:

    >>> import tempfile
    >>> from pathlib import Path
    >>> import cv2
    >>> import numpy as np
    >>> from motionfx import Flow1D, capture, exact_warp, open_writer
    >>> rng = np.random.default_rng(0)
    >>> still = cv2.GaussianBlur(rng.integers(0, 255, (72, 96, 3), np.uint8), (0, 0), 1.5)
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     clip = Path(folder) / "pan.mp4"
    ...     with open_writer(clip, fps=10, quality=10) as writer:
    ...         for k in range(8):
    ...             writer.write(exact_warp(still, x=Flow1D(1.5 * k)))
    ...     path = capture(clip, model="translation")
    >>> len(path.matrices), path.size, round(float(path.flows()[-1][0].u0), 1)
    (8, (96, 72), 10.5)
    """
    if model not in MODELS:
        raise InputError(f"--model {model!r}: allowed: {', '.join(MODELS)}")
    for name, value, low in (("smooth", smooth, 0.0), ("scale", scale, None)):
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise InputError(f"--{name} {value!r}: must be a finite number")
        if low is not None and value < low:
            raise InputError(f"--{name} {value:g}: must be >= 0 seconds")
    if not 0.0 < abs(scale) <= 10.0:
        raise InputError(f"--scale {scale:g}: allowed: 0 < |K| <= 10")
    if fps is not None and not (math.isfinite(fps) and 0 < fps <= 240):
        raise InputError(f"--fps {fps:g}: allowed: 0 < fps <= 240")
    clip = Path(clip)
    notes: list[str] = []

    def note(text: str) -> None:
        notes.append(text)
        if on_note is not None:
            on_note(text)

    frames, size, clip_fps, _ = _frames(clip, fps, time_range, max_pixels)
    width, height = size
    factor = min(1.0, TRACK_SIDE / max(width, height))
    to_track = np.diag([factor, factor, 1.0])
    back = np.diag([1.0 / factor, 1.0 / factor, 1.0])

    def gray(image: np.ndarray) -> np.ndarray:
        g = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        if factor < 1.0:
            g = cv2.resize(g, None, fx=factor, fy=factor, interpolation=cv2.INTER_AREA)
        return g

    def to_clip(m: np.ndarray) -> np.ndarray:
        return back @ m @ to_track

    still = None
    times: list[float] = []
    path: list[np.ndarray] = []
    fits: list[FrameFit] = []
    last_step = np.eye(3)
    previous = None  # gray of frame k - 1
    last_good = None  # (gray, path) of the last frame that was fitted
    anchor = None  # (gray, path, corners) of the frame the path is refined against
    pending: int | None = None  # a frame whose step failed, decided by the next one
    held_note: str | None = None
    for k, (image, t) in enumerate(frames):
        if k >= MAX_FRAMES:
            raise InputError(f"{clip}: over {MAX_FRAMES} frames; capture a --range of it")
        g = gray(image)
        times.append(t)
        if k == 0:
            still = image
            if _texture(g) < _MIN_TRACKS:
                raise InputError(
                    f"{clip}: frame 0 has no texture to track (a flat colour?): camera "
                    f"motion is measured from corners, and it has fewer than {_MIN_TRACKS}"
                )
            path.append(np.eye(3))
            anchor = (g, np.eye(3), _corners_of(g))
            previous, last_good = g, (g, np.eye(3))
            continue
        assert anchor is not None and last_good is not None and previous is not None
        # 1. The anchor frame (the still until it has mostly left the view or the scale has
        # changed by a quarter), from the constant-velocity prediction: errors do not add up
        # frame by frame. 2. Else the step from the last fitted frame. 3. Else held.
        estimate: np.ndarray | None = None
        fit: _PairFit | None = None
        predicted = last_step @ path[-1]
        relative = predicted @ np.linalg.inv(anchor[1])
        if not _anchor_worn(relative, size):
            refined = _refine(anchor, g, relative, to_track, back, model)
            if refined is not None:
                estimate, fit = refined
        if estimate is None:
            step = _track(last_good[0], g, model)
            if step.matrix is not None:
                estimate = to_clip(step.matrix) @ last_good[1]
                fit = step
                relative = estimate @ np.linalg.inv(anchor[1])
                if _anchor_worn(relative, size):
                    anchor = (g, estimate, _corners_of(g))
                else:
                    refined = _refine(anchor, g, relative, to_track, back, model)
                    if refined is not None:
                        estimate, fit = refined
            elif pending is not None and _track(previous, g, model).matrix is not None:
                cut = pending
                raise InputError(
                    f"{clip}: a cut at {_clock(times[cut])} (frame {cut} of the range): frame "
                    f"{cut - 1} matches neither frame {cut} nor {cut + 1}, which match each "
                    f"other; capture one shot with --range {_span(time_range, times, cut)}"
                )
            else:
                fit = step
        assert fit is not None
        if held_note is not None and (estimate is not None or pending is not None):
            note(held_note)
            held_note = None
        if estimate is None:
            pending = k
            path.append(last_step @ path[-1])
            fits.append(FrameFit(k, t, fit.tracked, fit.inliers, fit.residual, held=True))
            held_note = (  # said once the next frame shows it is no cut
                f"{clip}: frame {k} ({_clock(t)}): the fit failed ({fit.inliers} inliers of "
                f"{fit.tracked} tracks, need {_MIN_TRACKS} and {_MIN_INLIER_FRACTION:.0%}): "
                "the previous step is held"
            )
        else:
            pending = None
            last_step = estimate @ np.linalg.inv(path[-1])
            path.append(estimate)
            last_good = (g, estimate)
            fits.append(FrameFit(k, t, fit.tracked, fit.inliers, fit.residual / factor))
        previous = g
    if held_note is not None:  # the last frame was held
        note(held_note)
    if still is None or len(path) < 2:
        where = "in the range" if time_range != (0.0, None) else ""
        raise InputError(
            f"{clip}: has {len(path)} frame{'s' * (len(path) != 1)} {where}; capture needs at "
            "least two (a motion is between frames)".replace("  ", " ")
        )
    held = sum(f.held for f in fits)
    if held > len(fits) / 2:
        raise EstimationError(
            f"{clip}: the camera motion could not be fitted in {held} of {len(fits)} frames "
            "(too little texture, or too fast a motion)"
        )
    matrices = np.array(path)
    out_fps = fps or clip_fps or SEQUENCE_FPS
    src = np.array(times)
    steps = np.diff(src)
    regular = steps.size and steps.max() - steps.min() < 0.25 * steps.mean()
    if not regular:
        note(
            f"{clip}: variable frame rate (frame intervals {steps.min() * 1000:.0f} to "
            f"{steps.max() * 1000:.0f} ms): the path is resampled to {out_fps:g} fps"
        )
    if not regular or (fps is not None and clip_fps is not None and abs(fps - clip_fps) > 1e-6):
        matrices = _resample(matrices, src, out_fps)
    if smooth > 0:
        matrices = _smooth(matrices, smooth * out_fps)
    if scale != 1.0:
        matrices = _power(matrices, scale)
    return Capture(matrices, size, float(out_fps), model, fits, still, clip, notes)


def _anchor_worn(relative: np.ndarray, size: tuple[int, int]) -> bool:
    """The anchor has mostly left the view (under 60 % of its area still seen), or the frame's
    scale against it has changed by over a quarter."""
    w, h = size
    scales = np.abs(np.linalg.eigvals(relative[:2, :2]))
    if scales.max() > 1.25 or scales.min() < 0.8:
        return True
    seen = cv2.intersectConvexConvex(
        _apply(relative, _corners(size)[[0, 1, 3, 2]]).astype(np.float32),
        _corners(size)[[0, 1, 3, 2]].astype(np.float32),
    )[0]
    return seen < 0.6 * (w - 1) * (h - 1)


def _refine(anchor, g, relative, to_track, back, model):
    """The map from the still to frame ``g``, fitted between the anchor and ``g`` warped back
    onto it by ``relative`` (the current estimate of anchor → frame); None if that fails."""
    anchor_gray, anchor_path, corners = anchor
    if corners is None:
        return None
    b = to_track @ relative @ back  # anchor → frame, tracking resolution
    h, w = g.shape
    warped = cv2.warpAffine(
        g,
        b[:2],
        (w, h),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_REPLICATE,
    )
    pts = corners.reshape(-1, 2).astype(np.float64)
    inside = _apply(b, pts)
    margin = 12.0
    keep = (
        (inside[:, 0] > margin)
        & (inside[:, 0] < w - 1 - margin)
        & (inside[:, 1] > margin)
        & (inside[:, 1] < h - 1 - margin)
    )
    if keep.sum() < _MIN_TRACKS:
        return None
    fit = _track(anchor_gray, warped, model, corners[keep])
    if fit.matrix is None:
        return None
    residual = back @ fit.matrix @ to_track  # anchor → warped, clip pixels
    return relative @ residual @ anchor_path, fit


def _texture(g: np.ndarray) -> int:
    corners = cv2.goodFeaturesToTrack(g, 500, 0.01, 3, blockSize=7)
    if corners is None or float(g.std()) < 1.0:
        return 0
    return len(corners)


def _clock(seconds: float) -> str:
    return f"{seconds:.2f} s"


def _span(time_range, times: list[float], cut: int) -> str:
    start = time_range[0]
    before_end = start + times[cut - 1]
    after = start + times[cut]
    end = "" if time_range[1] is None else f"{time_range[1]:g}"
    return f"{start:g}-{before_end:.2f} or {after:.2f}-{end}"


def _resample(matrices: np.ndarray, times: np.ndarray, fps: float) -> np.ndarray:
    """The path at k/fps s, interpolated linearly between the frames around each time."""
    count = int(math.floor(times[-1] * fps + 1e-6)) + 1
    at = np.arange(count) / fps
    flat = matrices.reshape(len(matrices), 9)
    out = np.stack([np.interp(at, times, flat[:, j]) for j in range(9)], axis=1)
    return out.reshape(count, 3, 3)


def _smooth(matrices: np.ndarray, sigma: float) -> np.ndarray:
    """A zero-phase Gaussian (σ in frames) over the path's entries, re-anchored on the still."""
    from scipy.ndimage import gaussian_filter1d

    flat = matrices.reshape(len(matrices), 9)
    smooth = gaussian_filter1d(flat, sigma, axis=0, mode="nearest").reshape(-1, 3, 3)
    smooth[:, 2] = (0.0, 0.0, 1.0)
    return smooth @ np.linalg.inv(smooth[0])


def _power(matrices: np.ndarray, k: float) -> np.ndarray:
    """A^k for each map: expm(k·logm(A)), which keeps a zoom's fixed point and scales its log."""
    from scipy.linalg import expm, logm

    out = []
    for m in matrices:
        log = logm(m)
        out.append(np.real(expm(k * np.real(log))))
    return np.array(out)
