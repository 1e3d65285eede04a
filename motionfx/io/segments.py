"""Cutting a video into time ranges at its key frames, and joining encoded segments back.

A chunked render (:mod:`motionfx.rendering.chunked`) cuts its input where a decoder can start
afresh:
:func:`scan_key_frames` reads the packets' key-frame flags and timestamps (a demux pass, no
decoding), :func:`plan_ranges` chooses cuts of balanced length among the key frames that
start a closed group (no frame after the cut refers to one before it), and
:func:`join_segments` puts the encoded segments one after the other by stream copy (the
packets as they are, no re-encoding) into the output, with the input's audio muxed once,
copied or re-encoded as a one-process render does (:class:`~motionfx.io.audio.AudioPass`).
The output is staged beside the target, decoded back and renamed onto it
(:mod:`motionfx.io.atomic`), so a failed join leaves an existing target as it was.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

from ..errors import InputError, OutputError
from .atomic import Staging, clear_stale, commit_file, make_parents, resolve_output, temp_prefix
from .audio import AudioPass
from .formats import VIDEO_EXTENSIONS, output_kind
from .native import FFmpegError, av, reason
from .reader import AudioTrack, open_container
from .video import check_decodes


@dataclass(frozen=True)
class KeyFrames:
    """The video packets of a file: every presentation timestamp in display order (in
    ``time_base`` units) and the positions in that order where a closed group starts."""

    time_base: Fraction
    pts: tuple[int, ...]
    cuts: tuple[int, ...]  # indices into pts: key frames a segment may start at (0 first)


@dataclass(frozen=True)
class Range:
    """One time range of a video: ``count`` frames from output frame ``index`` on, from
    timestamp ``start`` up to ``stop`` (the next range's first frame; None for the last)."""

    index: int
    count: int
    start: int
    stop: int | None


def scan_key_frames(path: str | os.PathLike) -> KeyFrames:
    """The key frames of the first video stream of ``path``, from its packets (no decoding).

    A key frame is a place to cut when it starts a closed group: every packet before it (in
    decoding order) shows earlier, every packet from it on shows at or after it.

    Raises
    ------
    InputError
        If the file cannot be opened as a video, or its packets have no timestamps, or two
        share one (such a stream cannot be cut by time).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from motionfx.io import open_writer
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     with open_writer(Path(folder) / "clip.webm", fps=10) as writer:
    ...         for k in range(4):
    ...             writer.write(np.full((16, 16, 3), 60 * k, np.uint8))
    ...     keys = scan_key_frames(Path(folder) / "clip.webm")
    >>> keys.time_base, keys.pts, keys.cuts
    (Fraction(1, 1000), (0, 100, 200, 300), (0,))
    """
    path = Path(path)
    container, handle = open_container(path)
    try:
        with container:
            if not container.streams.video:
                raise InputError(f"{path}: has no video stream")
            stream = container.streams.video[0]
            time_base = Fraction(stream.time_base or Fraction(1, 90000))
            # a packet flagged discard (outside an edit list: `-ss` or `-t` with stream
            # copy) is decoded as a reference but gives no frame: counted as a decoder does
            raw = [(p.pts, p.is_keyframe, p.is_discard) for p in container.demux(stream) if p.size]
    except (FFmpegError, ValueError, UnicodeError, OSError):
        raise InputError(
            f"{path}: cannot be opened as a video (unsupported or corrupt file; videos: "
            f"{', '.join(VIDEO_EXTENSIONS)})"
        ) from None
    finally:
        handle.close()
    if any(pts is None for pts, _, _ in raw):
        raise InputError(f"{path}: its video packets have no timestamps; it cannot be cut")
    packets = [(int(pts), bool(key)) for pts, key, _ in raw if pts is not None]
    every = sorted(pts for pts, _ in packets)
    if len(set(every)) != len(every):
        raise InputError(f"{path}: two video packets share a timestamp; it cannot be cut")
    order = sorted(int(pts) for pts, _, discard in raw if not discard)
    if not order:
        raise InputError(f"{path}: the video has no frame that can be decoded")
    # A closed group starts at decoding position d when max(pts[:d]) < pts[d] = min(pts[d:]).
    shown = [pts for pts, _ in packets]
    suffix_min = shown[:]
    for d in range(len(shown) - 2, -1, -1):
        suffix_min[d] = min(shown[d], suffix_min[d + 1])
    position = {pts: i for i, pts in enumerate(order)}
    cuts = {0}
    before = shown[0]
    for d, (pts, key) in enumerate(packets):
        if key and d and before < pts and suffix_min[d] == pts and pts in position:
            cuts.add(position[pts])
        before = max(before, pts)
    return KeyFrames(time_base, tuple(order), tuple(sorted(cuts)))


def plan_ranges(keys: KeyFrames, parts: int) -> list[Range]:
    """At most ``parts`` ranges of about equal frame counts, each starting at a cut.

    Examples
    --------
    >>> keys = KeyFrames(Fraction(1, 10), tuple(range(12)), (0, 3, 6, 9))
    >>> plan_ranges(keys, 2)
    [Range(index=0, count=6, start=0, stop=6), Range(index=6, count=6, start=6, stop=None)]
    >>> [r.count for r in plan_ranges(keys, 8)]        # no more ranges than groups
    [3, 3, 3, 3]
    """
    n = len(keys.pts)
    chosen = [0]
    for i in range(1, max(1, parts)):
        target = i * n / parts
        best = min(keys.cuts, key=lambda c: (abs(c - target), c))
        if best > chosen[-1]:
            chosen.append(best)
    bounds = [*chosen, n]
    return [
        Range(a, b - a, keys.pts[a], keys.pts[b] if b < n else None)
        for a, b in zip(bounds, bounds[1:])
    ]


def join_segments(
    segments: list[Path],
    output: str | os.PathLike,
    *,
    frames: int,
    end: Fraction,
    audio: AudioTrack | None = None,
    overwrite: bool = True,
) -> Path:
    """Join the video ``segments`` (.mp4 or .webm, one encoder's settings, each starting at a
    key frame, their timestamps those of the output) by stream copy into ``output``.

    Parameters
    ----------
    segments : list of Path
        In order; their video packets are copied as they are.
    output : path
        A .mp4 (written with ``+faststart``) or .webm, of the segments' container.
    frames : int
        The frames the segments hold together: the output is decoded back and must have them.
    end : Fraction
        The output's duration (s): the audio is trimmed to it.
    audio : AudioTrack, optional
        An input's audio, copied or re-encoded as :class:`~motionfx.io.audio.AudioPass` does.
    overwrite : bool, optional
        If False, an output that exists (or appears meanwhile) is refused.

    Raises
    ------
    OutputError
        If the segments do not share one codec configuration, or the output cannot be
        written or does not decode back completely; an existing output is left as it was.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from motionfx.io import open_video, open_writer
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     parts = [Path(folder) / "a.webm", Path(folder) / "b.webm"]
    ...     for part, times in zip(parts, ([0, 0.1], [0.2, 0.3])):
    ...         with open_writer(part, fps=10) as writer:
    ...             for t in times:
    ...                 writer.write(np.full((16, 16, 3), 200 * t, np.uint8), t)
    ...     _ = join_segments(parts, Path(folder) / "ab.webm", frames=4, end=Fraction(2, 5))
    ...     times = [float(t) for _, t in open_video(Path(folder) / "ab.webm").timed()]
    >>> times
    [0.0, 0.1, 0.2, 0.3]
    """
    shown = Path(output)
    kind = output_kind(shown)
    if kind not in ("mp4", "webm"):
        raise OutputError(f"{shown}: segments join into .mp4 or .webm only, not .{kind}")
    target = resolve_output(shown)
    staging = Staging()
    try:
        staging.created = make_parents(target.parent, shown)
        clear_stale(target)
        try:
            fd, staging.file = tempfile.mkstemp(
                prefix=temp_prefix(target), suffix=f"tmp.{kind}", dir=target.parent
            )
        except OSError as err:
            raise OutputError(f"{shown}: cannot write in {target.parent}: {reason(err)}") from None
        with contextlib.ExitStack() as stack:
            stack.callback(os.close, fd)
            _mux(segments, fd, staging.file, kind, shown, audio, end)
            os.fsync(fd)
        check_decodes(staging.file, shown, frames, audio is not None, what="joined")
        tmp, staging.file = staging.file, None
        try:
            commit_file(tmp, target, shown, overwrite)
        except BaseException:
            staging.file = tmp
            raise
        staging.created = []
    except BaseException:
        staging.discard()
        raise
    return shown


def _mux(segments, fd: int, file: str, kind: str, shown: Path, audio, end: Fraction) -> None:
    # FFmpeg opens its output by name and reopens it for the faststart pass: the descriptor's
    # /proc name serves both, whatever bytes the real path holds (as io.video does).
    name = f"/proc/self/fd/{fd}" if os.path.isdir("/proc/self/fd") else file
    options = {"movflags": "+faststart"} if kind == "mp4" else {}
    try:
        out = av.open(name, "w", format=kind, options=options)
    except (FFmpegError, ValueError, UnicodeError) as err:
        raise OutputError(f"{shown}: cannot start a .{kind} file: {reason(err)}") from None
    passing: AudioPass | None = None
    try:
        stream = None
        extradata = None
        for segment in segments:
            with open(segment, "rb") as handle, av.open(handle, "r") as container:
                source = container.streams.video[0]
                if stream is None:
                    stream = out.add_stream_from_template(source)
                    stream.time_base = source.time_base
                    if source.average_rate:  # a WebM track's default frame duration
                        stream.codec_context.framerate = source.average_rate
                    extradata = source.codec_context.extradata
                    if audio is not None:
                        passing = AudioPass(audio, out, kind, shown)
                elif source.codec_context.extradata != extradata:
                    raise OutputError(
                        f"{shown}: segment {segment.name} was encoded with another codec "
                        "configuration; the segments cannot be joined by stream copy"
                    )
                for packet in container.demux(source):
                    if packet.pts is None:  # the demuxer's final empty packet
                        continue
                    if passing is not None:
                        passing.feed(Fraction(packet.pts) * Fraction(packet.time_base))
                    packet.stream = stream
                    out.mux(packet)
        if passing is not None:
            passing.finish(end)
            passing = None
        out.close()
    except (FFmpegError, OSError) as err:
        raise OutputError(f"{shown}: cannot join the segments: {reason(err)}") from None
    finally:
        if passing is not None:
            passing.close()
        with contextlib.suppress(Exception):
            out.close()
