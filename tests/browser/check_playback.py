#!/usr/bin/env python3
"""Check that media files play in a real browser: headless Chromium, served from 127.0.0.1.

Usage::

    check_playback.py [--timeout S] [--browser PATH] FILE=WIDTHxHEIGHT[:FRAMES] ...
                      [--unplayable FILE ...]

Each ``FILE=WxH`` must play. A video (``.mp4``, ``.webm``, ``.mkv``, ``.mov``) reaches
``readyState`` >= 2 (HAVE_CURRENT_DATA) with ``videoWidth`` x ``videoHeight`` = W x H, no
media error, and its ``currentTime`` advances until it ends; ``:FRAMES`` also asserts the frames
it decoded in playing (``getVideoPlaybackQuality().totalVideoFrames``). An image animation
(``.gif``, ``.webp``, ``.apng``, ``.png``) loads (``complete``, ``naturalWidth`` x
``naturalHeight`` = W x H) and, through WebCodecs' ``ImageDecoder``, every one of its frames
decodes at that size; ``:FRAMES`` also asserts the browser's frame count. Each
``--unplayable FILE`` must NOT play (a media error, or never reaching readyState 2): a negative
control that shows the check can fail. One line per file; exit status 0 when every file
behaved as expected, 1 otherwise, 2 on a usage error or when no Chromium is found.

The page reports back by POSTing JSON to the same local server (no DevTools client needed and no
race with ``--dump-dom``). The server answers HTTP Range requests as a web server does: Chromium's
media stack asks for ranges (files of a few hundred kB were also seen to play without them, so
this check does not show that an ``.mp4`` streams: that is ``moov`` before ``mdat``).

This file is a standalone script: pytest does not collect it (its name does not match
``test_*.py``).
"""

from __future__ import annotations

import argparse
import functools
import glob
import http.server
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

VIDEO_TYPES = {
    ".mp4": "video/mp4",
    ".m4v": "video/mp4",
    ".mov": "video/quicktime",
    ".webm": "video/webm",
    ".mkv": "video/x-matroska",
}
IMAGE_TYPES = {
    ".gif": "image/gif",
    ".webp": "image/webp",
    ".apng": "image/apng",
    ".png": "image/png",
}
MEDIA_TYPES = {**VIDEO_TYPES, **IMAGE_TYPES, ".html": "text/html; charset=utf-8"}

# Debian ships the browser as /usr/bin/chromium-headless-shell or /usr/bin/chromium (a wrapper
# around /usr/lib/chromium/chromium); other distributions call it chromium-browser.
BROWSER_NAMES = ("chromium-headless-shell", "chromium", "chromium-browser", "google-chrome")
BROWSER_GLOBS = (
    "/usr/lib/chromium*/chromium-headless-shell",
    "/usr/lib/chromium*/chromium",
    "/usr/lib/chromium-browser/chromium-browser",
)

MEDIA_ERRORS = {
    1: "MEDIA_ERR_ABORTED",
    2: "MEDIA_ERR_NETWORK",
    3: "MEDIA_ERR_DECODE",
    4: "MEDIA_ERR_SRC_NOT_SUPPORTED",
}


@dataclass
class Expect:
    """What one file must do in the browser."""

    path: Path
    playable: bool = True
    width: int | None = None
    height: int | None = None
    frames: int | None = None
    label: str = ""  # how the report names it (default: the path)
    kind: str = field(init=False)

    def __post_init__(self):
        self.label = self.label or str(self.path)
        suffix = self.path.suffix.lower()
        if suffix in VIDEO_TYPES:
            self.kind = "video"
        elif suffix in IMAGE_TYPES:
            self.kind = "image"
        else:
            raise ValueError(
                f"{self.path}: unknown media type {suffix!r}; allowed: "
                + ", ".join(sorted(MEDIA_TYPES.keys() - {".html"}))
            )


def parse_spec(spec: str) -> Expect:
    """``FILE=WIDTHxHEIGHT[:FRAMES]`` -> Expect (the last ``=`` splits, so paths may hold one)."""
    path, sep, size = spec.rpartition("=")
    match = re.fullmatch(r"(\d+)x(\d+)(?::(\d+))?", size)
    if not sep or not path or not match:
        raise ValueError(f"{spec!r}: expected FILE=WIDTHxHEIGHT or FILE=WIDTHxHEIGHT:FRAMES")
    w, h, n = match.groups()
    return Expect(Path(path), width=int(w), height=int(h), frames=int(n) if n else None)


def find_browser(explicit: str | None = None) -> str | None:
    """The first Chromium found: ``explicit``, ``$CHROMIUM``, PATH, then /usr/lib/chromium*/."""
    for candidate in (explicit, os.environ.get("CHROMIUM")):
        if candidate:
            return shutil.which(candidate) or (candidate if os.access(candidate, os.X_OK) else None)
    for name in BROWSER_NAMES:
        if found := shutil.which(name):
            return found
    for pattern in BROWSER_GLOBS:
        for found in sorted(glob.glob(pattern)):
            if os.access(found, os.X_OK):
                return found
    return None


# --- the local server ---------------------------------------------------------------------


class _Handler(http.server.SimpleHTTPRequestHandler):
    """Static files with single-range ``Range`` support, and ``POST /result`` for the page."""

    extensions_map = {**http.server.SimpleHTTPRequestHandler.extensions_map, **MEDIA_TYPES}

    def log_message(self, format, *args):  # noqa: A002 - the base class's signature
        pass  # the requests are kept in server.requests instead

    def end_headers(self):
        self.send_header("Accept-Ranges", "bytes")
        self.send_header("Cache-Control", "no-store")
        super().end_headers()

    def do_GET(self):
        self.server.requests.append((self.path, self.headers.get("Range")))
        range_header = self.headers.get("Range")
        if not range_header:
            return super().do_GET()
        path = self.translate_path(self.path)
        if not os.path.isfile(path):
            return self.send_error(404)
        size = os.path.getsize(path)
        match = re.fullmatch(r"bytes=(\d*)-(\d*)", range_header.strip())
        if not match or match.groups() == ("", ""):
            return super().do_GET()  # multi-range or malformed: the whole file (RFC 9110 allows)
        first, last = match.groups()
        if first:
            start, end = int(first), min(int(last), size - 1) if last else size - 1
        else:
            start, end = max(size - int(last), 0), size - 1
        if start >= size or start > end:
            self.send_response(416)
            self.send_header("Content-Range", f"bytes */{size}")
            self.send_header("Content-Length", "0")
            return self.end_headers()
        self.send_response(206)
        self.send_header("Content-Type", self.guess_type(path))
        self.send_header("Content-Range", f"bytes {start}-{end}/{size}")
        self.send_header("Content-Length", str(end - start + 1))
        self.end_headers()
        with open(path, "rb") as f:
            f.seek(start)
            remaining = end - start + 1
            while remaining > 0:
                chunk = f.read(min(remaining, 1 << 16))
                if not chunk:
                    break
                self.wfile.write(chunk)
                remaining -= len(chunk)

    def do_POST(self):
        if self.path != "/result":
            return self.send_error(404)
        body = self.rfile.read(int(self.headers.get("Content-Length", 0)))
        self.send_response(204)
        self.end_headers()
        try:
            self.server.result = json.loads(body)
        except ValueError:
            self.server.result = {"page_error": f"unparseable result: {body[:200]!r}"}
        self.server.result_ready.set()


class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True

    def __init__(self, root: Path):
        super().__init__(("127.0.0.1", 0), functools.partial(_Handler, directory=str(root)))
        self.requests: list[tuple[str, str | None]] = []
        self.result: dict | None = None
        self.result_ready = threading.Event()

    def handle_error(self, request, client_address):
        # the media stack drops connections it no longer needs: that is not an error
        if not isinstance(sys.exc_info()[1], ConnectionError):
            super().handle_error(request, client_address)


# --- the page -----------------------------------------------------------------------------

_PAGE = """<!doctype html>
<html><head><meta charset="utf-8"><title>motionfx playback check</title></head>
<body>
%(elements)s
<script>
"use strict";
const ITEMS = %(items)s;
const DEADLINE = performance.now() + %(budget_ms)d;

function remaining() { return Math.max(0, DEADLINE - performance.now()); }

function checkVideo(item) {
  const v = document.getElementById(item.id);
  const r = {id: item.id, kind: "video", maxReadyState: v.readyState, width: 0, height: 0,
             error: null, errorMessage: null, firstTime: null, maxTime: 0, duration: null,
             playing: false, ended: false, playRejected: null, decodedFrames: null,
             timedOut: false};
  return new Promise(resolve => {
    let done = false;
    const note = () => {
      r.maxReadyState = Math.max(r.maxReadyState, v.readyState);
      if (v.videoWidth) { r.width = v.videoWidth; r.height = v.videoHeight; }
      if (isFinite(v.duration)) r.duration = v.duration;
      if (v.readyState >= 2 && r.firstTime === null) r.firstTime = v.currentTime;
      r.maxTime = Math.max(r.maxTime, v.currentTime);
    };
    const finish = () => {
      if (done) return;
      done = true;
      note();
      if (v.getVideoPlaybackQuality) r.decodedFrames = v.getVideoPlaybackQuality().totalVideoFrames;
      resolve(r);
    };
    for (const ev of ["loadedmetadata", "loadeddata", "canplay", "timeupdate", "seeked"])
      v.addEventListener(ev, note);
    v.addEventListener("playing", () => { r.playing = true; note(); });
    v.addEventListener("ended", () => { r.ended = true; finish(); });
    v.addEventListener("error", () => {
      r.error = v.error ? v.error.code : -1;
      r.errorMessage = v.error ? v.error.message : "error event without MediaError";
      finish();
    });
    setTimeout(() => { r.timedOut = true; finish(); }, remaining());
    if (v.error) { r.error = v.error.code; r.errorMessage = v.error.message; finish(); return; }
    if (v.ended) { r.ended = true; finish(); return; }
    note();
    // autoplay should start it; play() too, in case the policy flag was not honoured
    const p = v.play();
    if (p) p.catch(e => { r.playRejected = String(e); });
  });
}

async function checkImage(item) {
  const img = document.getElementById(item.id);
  const r = {id: item.id, kind: "image", complete: false, width: 0, height: 0, error: null,
             frameCount: null, framesDecoded: null, frameSizes: null, animated: null,
             repetitionCount: null, decoderError: null, timedOut: false};
  try {
    await Promise.race([img.decode(), new Promise((_, rej) =>
      setTimeout(() => rej(new Error("timed out")), remaining()))]);
  } catch (e) { r.error = String(e); }
  r.complete = img.complete;
  r.width = img.naturalWidth;
  r.height = img.naturalHeight;
  if (typeof ImageDecoder === "undefined") { r.decoderError = "no ImageDecoder"; return r; }
  try {
    const data = await (await fetch(item.src)).arrayBuffer();
    const dec = new ImageDecoder({data, type: item.type});
    await dec.tracks.ready;
    await dec.completed;
    const track = dec.tracks.selectedTrack;
    r.frameCount = track.frameCount;
    r.animated = track.animated;
    r.repetitionCount = String(track.repetitionCount);
    r.framesDecoded = 0;
    r.frameSizes = {};
    for (let i = 0; i < track.frameCount; i++) {
      const {image} = await dec.decode({frameIndex: i, completeFramesOnly: true});
      const key = image.displayWidth + "x" + image.displayHeight;
      r.frameSizes[key] = (r.frameSizes[key] || 0) + 1;
      image.close();
      r.framesDecoded++;
    }
    dec.close();
  } catch (e) { r.decoderError = String(e); }
  return r;
}

async function main() {
  const results = await Promise.all(ITEMS.map(
    it => (it.kind === "video" ? checkVideo(it) : checkImage(it)).catch(e => ({
      id: it.id, kind: it.kind, pageError: String(e)}))));
  return {userAgent: navigator.userAgent, results};
}

function report(obj) {
  return fetch("/result", {method: "POST", body: JSON.stringify(obj)});
}
window.addEventListener("error", e => report({page_error: String(e.message)}));
main().then(report, e => report({page_error: String(e)}));
</script>
</body></html>
"""


def _page(items: list[dict], budget_ms: int) -> str:
    elements = []
    for it in items:
        if it["kind"] == "video":
            elements.append(
                f'<video id="{it["id"]}" src="{it["src"]}" muted autoplay playsinline '
                'preload="auto"></video>'
            )
        else:
            elements.append(f'<img id="{it["id"]}" src="{it["src"]}" alt="">')
    return _PAGE % {
        "elements": "\n".join(elements),
        "items": json.dumps(items),
        "budget_ms": budget_ms,
    }


# --- running the browser --------------------------------------------------------------------


def browser_command(browser: str, user_data_dir: str, url: str) -> list[str]:
    return [
        browser,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
        "--mute-audio",
        "--disable-background-timer-throttling",
        "--disable-renderer-backgrounding",
        f"--user-data-dir={user_data_dir}",
        "--autoplay-policy=no-user-gesture-required",
        url,
    ]


def _stop(proc: subprocess.Popen) -> None:
    """End the browser we started: TERM to its own process group, then KILL what is left of it."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)  # the group: its renderer and GPU processes too
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            continue
    proc.poll()


@dataclass
class Run:
    """What one browser session reported."""

    results: dict[str, dict]  # element id -> the page's record
    user_agent: str
    seconds: float
    range_requests: int
    browser_log: str


def run_page(expects: list[Expect], browser: str, timeout: float = 60.0) -> Run:
    """Serve ``expects`` from a fresh folder, load them in one page, return the page's records.

    Raises RuntimeError when the page reports nothing within ``timeout`` seconds.
    """
    with tempfile.TemporaryDirectory(prefix="motionfx-browser-") as tmp:
        root = Path(tmp) / "site"
        root.mkdir()
        items = []
        for i, e in enumerate(expects):
            # copied under a plain name: no path of the caller's reaches the URL or the page
            name = f"m{i}{e.path.suffix.lower()}"
            shutil.copyfile(e.path, root / name)
            items.append(
                {
                    "id": f"m{i}",
                    "src": name,
                    "kind": e.kind,
                    "type": MEDIA_TYPES[e.path.suffix.lower()],
                }
            )
        # the page gives up per element 10 s before we give up on the page
        (root / "index.html").write_text(_page(items, int(max(timeout - 10, 5) * 1000)))
        server = _Server(root)
        thread = threading.Thread(target=server.serve_forever, daemon=True)
        thread.start()
        log_path = Path(tmp) / "browser.log"
        start = time.monotonic()
        try:
            url = f"http://127.0.0.1:{server.server_address[1]}/index.html"
            with open(log_path, "wb") as log:
                proc = subprocess.Popen(
                    browser_command(browser, str(Path(tmp) / "profile"), url),
                    stdin=subprocess.DEVNULL,
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    start_new_session=True,
                )
            try:
                deadline = start + timeout
                while not server.result_ready.wait(0.2):
                    if proc.poll() is not None:
                        break
                    if time.monotonic() > deadline:
                        break
            finally:
                _stop(proc)
            seconds = time.monotonic() - start
        finally:
            server.shutdown()
            server.server_close()
        browser_log = log_path.read_text(errors="replace")
        result = server.result
        if result is None:
            # a negative status is the signal we stopped it with, or one that crashed it
            why = (
                f"no result within {timeout:g} s"
                if proc.returncode in (None, -signal.SIGTERM, -signal.SIGKILL)
                else f"the browser exited with status {proc.returncode}"
            )
            tail = browser_log[-3000:].strip()
            raise RuntimeError(f"{browser}: {why}" + (f"; its output:\n{tail}" if tail else ""))
        if "page_error" in result:
            raise RuntimeError(f"the check page failed: {result['page_error']}")
        return Run(
            results={r["id"]: r for r in result["results"]},
            user_agent=result.get("userAgent", ""),
            seconds=seconds,
            range_requests=sum(1 for _, rng in server.requests if rng),
            browser_log=browser_log,
        )


# --- judging --------------------------------------------------------------------------------


def _video_problems(e: Expect, r: dict) -> list[str]:
    if r.get("error") is not None:  # the rest (readyState 0, size 0x0) would only follow from it
        return [
            f"media error {r['error']} ({MEDIA_ERRORS.get(r['error'], '?')}): "
            f"{r.get('errorMessage') or ''}".rstrip(": ")
        ]
    problems = []
    if r["maxReadyState"] < 2:
        problems.append(f"readyState reached only {r['maxReadyState']} (< 2 HAVE_CURRENT_DATA)")
    if e.width is not None and (r["width"], r["height"]) != (e.width, e.height):
        problems.append(
            f"videoWidth x videoHeight = {r['width']}x{r['height']}, expected {e.width}x{e.height}"
        )
    if r["maxReadyState"] >= 2:
        if not r["ended"] and not r["maxTime"] > (r["firstTime"] or 0):
            problems.append(f"currentTime did not advance (stayed at {r['maxTime']:.3f} s)")
        elif not r["ended"]:
            problems.append(
                f"did not play to its end within the time limit "
                f"(reached {r['maxTime']:.3f} of {r['duration']} s)"
            )
    if e.frames is not None and r["ended"] and r["decodedFrames"] != e.frames:
        problems.append(f"{r['decodedFrames']} frames decoded in playing it, expected {e.frames}")
    if r.get("playRejected") and not r["playing"]:
        problems.append(f"play() rejected: {r['playRejected']}")
    return problems


def _image_problems(e: Expect, r: dict) -> list[str]:
    problems = []
    if r.get("error"):
        problems.append(f"img.decode() failed: {r['error']}")
    if not r["complete"] or not r["width"]:
        problems.append(f"not decoded (complete={r['complete']}, naturalWidth={r['width']})")
    elif e.width is not None and (r["width"], r["height"]) != (e.width, e.height):
        problems.append(
            f"naturalWidth x naturalHeight = {r['width']}x{r['height']}, "
            f"expected {e.width}x{e.height}"
        )
    if r.get("decoderError") and r["decoderError"] != "no ImageDecoder":
        problems.append(f"ImageDecoder: {r['decoderError']}")
    if r.get("frameCount") is not None:
        if r["framesDecoded"] != r["frameCount"]:
            problems.append(f"{r['framesDecoded']} of {r['frameCount']} frames decoded")
        if e.width is not None and set(r["frameSizes"]) - {f"{e.width}x{e.height}"}:
            problems.append(f"frame sizes {r['frameSizes']}, expected {e.width}x{e.height}")
        if e.frames is not None and r["frameCount"] != e.frames:
            problems.append(f"{r['frameCount']} frames, expected {e.frames}")
    elif e.frames is not None and r.get("decoderError") == "no ImageDecoder":
        problems.append("frame count unknown (no ImageDecoder in this browser)")
    return problems


def describe(e: Expect, r: dict) -> str:
    """What the browser saw, in a few words."""
    if "pageError" in r:
        return f"page error: {r['pageError']}"
    if e.kind == "video":
        if r.get("error") is not None:
            return (
                f"media error {r['error']} ({MEDIA_ERRORS.get(r['error'], '?')}): "
                f"{r.get('errorMessage') or ''}"
            )
        dur = f"{r['duration']:.3f}" if r.get("duration") is not None else "?"
        return (
            f"video {r['width']}x{r['height']}, readyState {r['maxReadyState']}, "
            f"played {r['firstTime'] or 0:.3f} -> {r['maxTime']:.3f} of {dur} s"
            f"{' (ended)' if r['ended'] else ''}, {r['decodedFrames']} frames decoded"
        )
    frames = (
        f"{r['framesDecoded']}/{r['frameCount']} frames decoded, loop {r['repetitionCount']}"
        if r.get("frameCount") is not None
        else f"frames: {r.get('decoderError')}"
    )
    return f"image {r['width']}x{r['height']}, complete={r['complete']}, {frames}"


def judge(e: Expect, r: dict | None) -> tuple[bool, str]:
    """(as expected?, one line) for one file."""
    if r is None:
        return False, "FAIL  no record from the page"
    if "pageError" in r:
        return False, f"FAIL  {describe(e, r)}"
    problems = _video_problems(e, r) if e.kind == "video" else _image_problems(e, r)
    if e.playable:
        if problems:
            seen = "" if r.get("error") is not None else f"  [{describe(e, r)}]"
            return False, "FAIL  " + "; ".join(problems) + seen
        return True, f"ok    {describe(e, r)}"
    # a negative control: must be refused (a media error, or never displayable)
    refused = (
        (r.get("error") is not None or r.get("maxReadyState", 0) < 2)
        if e.kind == "video"
        else (bool(r.get("error")) or not r.get("width"))
    )
    if refused:
        return True, f"ok    not playable, as expected: {describe(e, r)}"
    return False, f"FAIL  expected NOT playable (negative control), but it played: {describe(e, r)}"


def check(
    expects: list[Expect], browser: str | None = None, timeout: float = 60.0, out=sys.stdout
) -> list[str]:
    """Run the browser on ``expects``; print one line per file; the labels of those that failed."""
    found = find_browser(browser)
    if found is None and (browser or os.environ.get("CHROMIUM")):
        raise FileNotFoundError(
            f"{browser or os.environ['CHROMIUM']!r} (from "
            f"{'--browser' if browser else '$CHROMIUM'}) is not an executable"
        )
    if found is None:
        raise FileNotFoundError(
            "no Chromium found (looked for $CHROMIUM, "
            + ", ".join(BROWSER_NAMES)
            + " on PATH, "
            + ", ".join(BROWSER_GLOBS)
            + "); install one, e.g. "
            "apt-get install chromium-headless-shell"
        )
    run = run_page(expects, found, timeout)
    print(
        f"browser: {found} ({run.user_agent}); {run.seconds:.1f} s, "
        f"{run.range_requests} Range requests served",
        file=out,
    )
    failed = []
    width = max(len(e.label) for e in expects)
    for i, e in enumerate(expects):
        ok, line = judge(e, run.results.get(f"m{i}"))
        if not ok:
            failed.append(e.label)
        print(f"{e.label:<{width}}  {line}", file=out)
    return failed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "files",
        nargs="*",
        metavar="FILE=WxH[:FRAMES]",
        help="a file that must play, at this size (and frame count, images)",
    )
    parser.add_argument(
        "--unplayable",
        action="append",
        default=[],
        metavar="FILE",
        help="a file that must NOT play (a negative control); repeatable",
    )
    parser.add_argument(
        "--timeout",
        type=float,
        default=60.0,
        help="seconds before the browser is stopped (default 60)",
    )
    parser.add_argument("--browser", help="the Chromium binary (default: $CHROMIUM, then PATH)")
    args = parser.parse_args(argv)
    try:
        expects = [parse_spec(s) for s in args.files]
        expects += [Expect(Path(p), playable=False) for p in args.unplayable]
        if not expects:
            raise ValueError("no files given")
        for e in expects:
            if not e.path.is_file():
                raise ValueError(f"{e.path}: no such file")
        failed = check(expects, args.browser, args.timeout)
    except (ValueError, FileNotFoundError) as exc:
        print(f"check_playback: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        print(f"check_playback: FAIL  {exc}", file=sys.stderr)
        return 1
    print(
        "check_playback: "
        + (f"FAILED: {', '.join(failed)}" if failed else "all files behaved as expected"),
        file=sys.stderr,
    )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
