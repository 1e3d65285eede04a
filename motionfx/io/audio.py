"""Carrying an input video's audio into a video output: copied when the container can hold
its codec, re-encoded otherwise (AAC in .mp4, Opus in .webm), in sync with the video and
trimmed to its duration.

The audio is read from its own pass over the input file and muxed as the video frames are
written (up to each frame's time), so that the output is interleaved and memory stays flat.
Time 0 of the output is the input's first video frame (:attr:`AudioTrack.start`): audio
before it is dropped, audio after the output's end is cut (to the sample when re-encoded,
to the packet — at most one packet, about 20 ms — when copied).
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
from av.audio.stream import AudioStream

from ..errors import OutputError
from .formats import AUDIO_ENCODERS, CONTAINER_AUDIO
from .native import FFmpegError, av, reason
from .reader import AudioTrack

# How far ahead of the video the audio is muxed (s): the muxer interleaves within this.
_LEAD = Fraction(1, 2)


class AudioPass:
    """The audio of ``track`` going into the open output ``container`` (a .mp4 or .webm)."""

    def __init__(self, track: AudioTrack, container, kind: str, shown: Path) -> None:
        self.track = track
        self.shown = shown
        self._handle = open(track.path, "rb")
        try:
            self._input = av.open(self._handle, "r")
            stream = self._input.streams[track.index]
            if not isinstance(stream, AudioStream):
                raise IndexError(f"stream {track.index} is not audio")
            self._in = stream
        except (FFmpegError, OSError, IndexError) as err:
            self._handle.close()
            raise OutputError(
                f"{shown}: cannot read the audio of {track.path}: {reason(err)}"
            ) from None
        # A trimmed input's audio is re-encoded so that its cut is to the sample, as FFmpeg's
        # -ss does when it transcodes (a copy could only cut between packets).
        self.copy = track.codec in CONTAINER_AUDIO[kind] and not track.trimmed
        if self.copy:
            self.out = container.add_stream_from_template(self._in)
        else:
            name = CONTAINER_AUDIO[kind][0]
            ctx = self._in.codec_context
            rate = 48000 if name == "opus" else (ctx.sample_rate or 48000)
            self.out = container.add_stream(AUDIO_ENCODERS[name], rate=rate)
            self.out.layout = "stereo" if (ctx.channels or 2) >= 2 else "mono"
            self._resampler = av.AudioResampler(
                format=self.out.format, layout=self.out.layout, rate=rate
            )
        self._packets = self._input.demux(self._in)
        self._done = False
        self.kept = Fraction(0)  # seconds of audio written

    def _start_pts(self, time_base) -> int:
        return round(self.track.start / Fraction(time_base))

    def feed(self, until: Fraction, end: Fraction | None = None) -> None:
        """Mux the audio up to output time ``until`` (plus a lead); nothing after ``end``."""
        if self._done:
            return
        if end is None:
            end = self.track.duration  # the input video's end, where it is known
        limit = until + _LEAD if end is None else min(until + _LEAD, end)
        try:
            for packet in self._packets:
                if packet.pts is None:
                    continue  # the demuxer's final empty packet
                tb = Fraction(packet.time_base)
                t = Fraction(packet.pts) * tb - self.track.start
                if end is not None and t >= end:
                    self._done = True
                    break
                self._write(packet, t, end)
                if t >= limit:
                    return
            else:
                self._done = True
        except (FFmpegError, OSError) as err:
            raise OutputError(f"{self.shown}: cannot write the audio: {reason(err)}") from None

    def _write(self, packet, t: Fraction, end: Fraction | None) -> None:
        if self.copy:
            if t < 0:
                return
            shift = self._start_pts(packet.time_base)
            packet.pts -= shift
            if packet.dts is not None:
                packet.dts -= shift
            packet.stream = self.out
            self.kept = t + Fraction(packet.duration or 0) * Fraction(packet.time_base)
            self.out.container.mux(packet)
            return
        for frame in packet.decode():
            ft = Fraction(frame.pts) * Fraction(frame.time_base) - self.track.start
            samples = frame.to_ndarray()
            rate = frame.sample_rate
            first = max(0, round(-ft * rate))
            last = samples.shape[-1]
            if end is not None:
                last = min(last, max(0, round((end - ft) * rate)))
            if first >= last:
                continue
            if first or last < samples.shape[-1]:
                cut = av.AudioFrame.from_ndarray(
                    np.ascontiguousarray(samples[..., first:last]),
                    format=frame.format.name,
                    layout=frame.layout.name,
                )
                cut.sample_rate = rate
                frame = cut
            frame.pts = None
            self.kept = ft + Fraction(last, rate)
            for out in self._resampler.resample(frame):
                for p in self.out.encode(out):
                    self.out.container.mux(p)

    def finish(self, end: Fraction) -> None:
        """Mux the rest of the audio up to ``end`` (the video's duration) and flush."""
        try:
            self.feed(end, end)
            if not self.copy:
                for out in self._resampler.resample(None):
                    for p in self.out.encode(out):
                        self.out.container.mux(p)
                for p in self.out.encode(None):
                    self.out.container.mux(p)
        except (FFmpegError, OSError) as err:
            raise OutputError(f"{self.shown}: cannot write the audio: {reason(err)}") from None
        finally:
            self.close()

    def close(self) -> None:
        self._input.close()
        self._handle.close()
