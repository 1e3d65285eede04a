"""The studio's web server: a Starlette app on 127.0.0.1, served by uvicorn.

Every request must carry the token of the printed URL (in the query, the ``X-Studio-Token``
header or the cookie the first page load sets), name this server in its ``Host`` header
(``127.0.0.1:PORT`` or ``localhost:PORT``: no DNS rebinding) and, when it has an ``Origin``,
come from this server's own origin (no cross-site requests); bodies are at most
:data:`MAX_BODY` bytes. The studio reads only the preset file it was started on, the input
image, its own static files and the ``mask:`` images of the document inside the preset's folder
or the output folder (any other is refused before it is read), and writes only into the
preset's folder (for a preset that is not bundled) and the output folder, under plain file
names. Previews run one at a time;
a request overtaken by a newer one of the same channel is dropped (204), not queued; one
full render at a time.
"""

from __future__ import annotations

import hmac
import itertools
import json
import os
import re
import secrets
import socket
import threading
import time
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..errors import MotionfxError, OutputError, PresetError
from ..io import read_image, write_file
from ..presets import EASES, METHODS, Preset, region_mask
from ..rendering.pipeline import (
    layer_masks,
    render_frame,
    render_frames,
    render_layers,
    write_frames,
)
from .document import StudioDocument, mask_fields

#: Largest request body, bytes: a preset is at most 64 KiB of YAML; its JSON a few times that.
MAX_BODY = 256 * 1024
#: Preview requests allowed to wait for the renderer at once (more: 503).
MAX_WAITING = 4
#: Preview sizes the page may ask for: the longest side, pixels.
MIN_PREVIEW, MAX_PREVIEW = 64, 640
#: Formats of the full render.
RENDER_FORMATS = ("mp4", "webm", "gif", "webp")
_FILE_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}")
_STATIC = ("index.html", "studio.js", "studio.css")
_TYPES = {".html": "text/html", ".js": "text/javascript", ".css": "text/css"}


def preview_size(size: tuple[int, int], longest: int) -> tuple[int, int]:
    """(W, H) of a preview whose longest side is at most ``longest``, never enlarged.

    Examples
    --------
    >>> from motionfx.studio.server import preview_size
    >>> preview_size((1280, 720), 640)
    (640, 360)
    >>> preview_size((128, 128), 640)
    (128, 128)
    """
    w, h = size
    scale = min(1.0, longest / max(w, h))
    return max(1, round(w * scale)), max(1, round(h * scale))


def resized(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """``image`` at ``size`` as ``motionfx render --size`` resizes its input: area averaging
    to shrink, bicubic to enlarge, untouched at its own size."""
    if (image.shape[1], image.shape[0]) == tuple(size):
        return image
    shrink = size[0] * size[1] < image.shape[0] * image.shape[1]
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA if shrink else cv2.INTER_CUBIC)


def render_preview(
    preset: Preset,
    image: np.ndarray,
    frame: int,
    method: str | None = None,
    masks: list[np.ndarray | None] | None = None,
    full: np.ndarray | None = None,
):
    """Output frame ``frame`` of ``preset`` filtered from ``image`` (already at preview size),
    as the pipeline makes it (:func:`motionfx.rendering.pipeline.render_frames`), with the
    schedule's flows of that frame, per layer. ``masks``: the layers' masks at this size, if
    already made (:func:`motionfx.rendering.pipeline.layer_masks`). ``full``: the input at
    its own size, which a preset with camera moves takes its views of (the output at the
    preview's size, as ``motionfx render --size``).

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx import resolve_preset
    >>> from motionfx.rendering.pipeline import render_frames
    >>> from motionfx.studio.server import render_preview
    >>> preset = resolve_preset("zoom-in")
    >>> image = np.random.default_rng(0).integers(0, 256, (90, 160, 3), dtype=np.uint8)
    >>> out, flows = render_preview(preset, image, 8)
    >>> bool((out == list(render_frames(preset, image))[8]).all())
    True
    """
    method = method or preset.method
    size = (image.shape[1], image.shape[0])
    if getattr(preset, "uses_viewport", False):  # camera moves (issue 21): the pipeline's own
        n = len(preset.schedule())  # path, frames before this one rendered too (slower)
        if not 0 <= frame < n:
            raise MotionfxError(f"frame {frame} is outside the schedule: 0 to {n - 1}")
        source = image if full is None else full
        frames = render_frames(preset, source, method=method, size=size)
        out = next(itertools.islice(frames, frame, None))
        return out, [preset.schedule(size)[frame]]
    options = preset.method_options(method)
    schedules = preset.layer_schedules(size)
    n = len(schedules[0])
    if not 0 <= frame < n:
        raise MotionfxError(f"frame {frame} is outside the schedule: 0 to {n - 1}")
    if preset.is_plain:
        entry = preset.schedule(size)[frame]
        return render_frame(image, entry, method, n, options), [entry]
    entries = [schedule[frame] for schedule in schedules]
    masks = layer_masks(preset, size) if masks is None else masks
    out = render_layers(image, entries, masks, method, n, options)
    return out, entries


def _region_key(region, size, reference_size) -> tuple:
    """What a region's mask depends on (a mask image: its pixels, as the loader read them)."""
    if region is None:
        return ("none",)
    if region.shape == "mask":
        pixels = region.mask
        return ("mask", hash(pixels.tobytes()), pixels.shape, region.feather, tuple(size))
    return (region.shape, region.values, region.feather, tuple(size), tuple(reference_size))


def rgba(image: np.ndarray) -> memoryview | None:
    """The bytes of an 8-bit frame as the page's canvas takes them (RGBA, row by row), or
    None for another depth (sent as PNG). A view of the converted array, not a copy of it
    (the HTTP layer copies it once into the response; a copy more took 2 to 7 ms at 640x360
    on this machine, an allocation of fresh pages each time).

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx.studio.server import rgba
    >>> bytes(rgba(np.array([[[1, 2, 3]]], np.uint8)))   # BGR in, RGBA out
    b'\\x03\\x02\\x01\\xff'
    """
    if image.dtype != np.uint8:
        return None
    if image.ndim == 2:
        code = cv2.COLOR_GRAY2RGBA
    elif image.shape[2] == 4:
        code = cv2.COLOR_BGRA2RGBA
    else:
        code = cv2.COLOR_BGR2RGBA
    converted: Any = np.ascontiguousarray(cv2.cvtColor(image, code))
    return memoryview(converted).cast("B")


def _flow(flow) -> dict | None:
    return None if flow is None else {"offset": flow.u0, "slope": flow.u1}


def timeline(preset: Preset) -> dict:
    """What the page's timeline draws: the schedule's length and every layer's keyframes at
    their frames (before the loop), with their easing."""
    layers = []
    for layer in preset.layers:
        position, keys = 0, []
        for i, key in enumerate(layer.keyframes):
            if i:
                position += layer.keyframes[i - 1].tween + 1
            keys.append({"frame": position, "ease": key.ease})
        layers.append({"name": layer.name, "keyframes": keys})
    return {"frames": len(preset.schedule((1, 1))), "fps": preset.fps, "layers": layers}


@dataclass
class RenderJob:
    """The full render's state, polled by the page."""

    state: str = "idle"  # idle, running, done, failed
    done: int = 0
    total: int = 0
    output: str = ""
    error: str = ""
    seconds: float = 0.0


@dataclass
class Studio:
    """One studio session: the document, the input image, the folders, the token.

    Parameters
    ----------
    document : StudioDocument
    image_path : Path
        The input image every preview and render is filtered from.
    out_dir : Path
        Where renders (and, for a bundled preset, saves) go.
    bundled : bool
        The preset is one of the package's: it is not saved into the package's folder.
    """

    document: StudioDocument
    image_path: Path
    out_dir: Path
    bundled: bool = False
    token: str = field(default_factory=lambda: secrets.token_urlsafe(32))
    port: int = 0
    image: np.ndarray = field(init=False, repr=False)
    job: RenderJob = field(default_factory=RenderJob)

    def __post_init__(self) -> None:
        self.image = read_image(self.image_path)
        self._small: dict[tuple[int, int], np.ndarray] = {}
        self._latest: dict[str, int] = {}
        self._lock = threading.Lock()  # the renderer: one preview at a time
        self._waiting = threading.BoundedSemaphore(MAX_WAITING)
        self._job_lock = threading.Lock()
        self._loaded: tuple[str, Preset] | None = None  # the last data loaded, and its preset
        self._masks: dict[tuple, np.ndarray | None] = {}

    @property
    def size(self) -> tuple[int, int]:
        return self.image.shape[1], self.image.shape[0]

    def small(self, longest: int) -> np.ndarray:
        """The input at preview size (cached per size)."""
        size = preview_size(self.size, longest)
        if size not in self._small:
            self._small[size] = resized(self.image, size)
        return self._small[size]

    @property
    def where(self) -> Path:
        """The file the document is checked as (relative paths are relative to its folder):
        its own, or untitled.yaml in the output folder, where it is saved."""
        return self.document.where(self.out_dir)

    def readable(self) -> list[Path]:
        """The folders a mask may be read from: the preset's (or, untitled, the output
        folder, where it is saved) and the output folder."""
        return list(dict.fromkeys(p.resolve() for p in (self.where.parent, self.out_dir)))

    def check_reads(self, data: Any, where: Path) -> None:
        """Refuse, before the loader reads it, a ``mask:`` outside :meth:`readable`: the
        studio reads only the preset's folder, the output folder and the input image."""
        folders = self.readable()
        for name, value in mask_fields(data):
            try:
                path = (where.parent / value).resolve()
            except (OSError, ValueError):
                continue  # the loader says why it is not a usable path
            if not any(path == f or f in path.parents for f in folders):
                line = self.document.line_of(name) or 1
                raise PresetError(
                    f"{where}:{line}: field '{name}': {path} is outside the folders the studio "
                    f"reads ({', '.join(map(str, folders))}): put the mask in the preset's "
                    "folder"
                )

    def folders(self) -> dict[str, Path]:
        """The folders the studio may write into, by the names the page uses."""
        found = {"out": self.out_dir}
        if self.document.path is not None and not self.bundled:
            found["preset"] = self.document.path.parent
        return found

    # --- previews -----------------------------------------------------------------------
    def preview(
        self,
        data: Any,
        frame: int,
        longest: int,
        method: str | None,
        channel: str,
        gen: int,
        raw: bool = False,
    ):
        """(PNG bytes, or RGBA bytes with ``raw``, and info) of ``frame``, or None when a
        newer request of ``channel`` came while this one waited. Raises PresetError for a
        document the loader refuses."""
        with self._lock:
            if gen > self._latest.get(channel, -1):
                self._latest[channel] = gen
        if not self._waiting.acquire(blocking=False):
            raise _Busy("too many previews waiting")
        try:
            with self._lock:
                if gen < self._latest.get(channel, -1):
                    return None
                started = time.perf_counter()
                self.document.update(data)
                current = self.document.plain()
                key = json.dumps(current)  # tells true from 1, and 64 from 64.0
                if self._loaded is None or self._loaded[0] != key:  # scrubbing: no reload
                    where = self.where
                    self.check_reads(current, where)
                    try:
                        loaded = self.document.load_data(current, where)
                    except PresetError:  # worded again with the lines of the file's own text
                        loaded = self.document.load(where=where)
                    self._loaded = (key, loaded)
                preset = self._loaded[1]
                small = self.small(longest)
                t0 = time.perf_counter()
                out, entries = render_preview(
                    preset, small, frame, method, self.masks(preset, small.shape[1::-1]), self.image
                )
                t1 = time.perf_counter()
                pixels: bytes | memoryview | None = rgba(out) if raw else None
                if pixels is None:
                    ok, encoded = cv2.imencode(".png", out, [cv2.IMWRITE_PNG_COMPRESSION, 1])
                    pixels = encoded.tobytes()
                info = timeline(preset)
                info["render_ms"] = round(1000 * (t1 - t0), 1)
                info["server_ms"] = round(1000 * (time.perf_counter() - started), 1)
                info["encoding"] = "rgba" if raw and out.dtype == np.uint8 else "png"
                info["size"] = [small.shape[1], small.shape[0]]
                info["frame"] = frame
                info["flows"] = [{"x": _flow(e.x), "y": _flow(e.y)} for e in entries]
                return pixels, info
        finally:
            self._waiting.release()

    def masks(self, preset: Preset, size: tuple[int, int]) -> list[np.ndarray | None] | None:
        """The layers' masks at ``size``, each made once per region and size."""
        if preset.is_plain:
            return None
        found = []
        for layer in preset.layers:
            key = _region_key(layer.region, size, preset.reference_size)
            if key not in self._masks:
                mask = (
                    None
                    if layer.region is None
                    else region_mask(layer.region, size, preset.reference_size)
                )
                if len(self._masks) > 64:
                    self._masks.clear()
                self._masks[key] = mask
            found.append(self._masks[key])
        return found

    # --- saving -------------------------------------------------------------------------
    def save(self, data: Any, folder: str, name: str, overwrite: bool) -> Path:
        """Write the document as ``name`` in ``folder`` ('out' or 'preset'), atomically;
        an existing file only with ``overwrite``. Returns the path written."""
        folders = self.folders()
        if folder not in folders:
            raise PermissionError(
                f"folder {folder!r}: not one the studio writes ({', '.join(folders)})"
            )
        if not _FILE_NAME.fullmatch(name) or not name.endswith((".yaml", ".yml")):
            raise PermissionError(
                f"file name {name[:80]!r}: a plain name ending in .yaml (letters, digits, "
                "'-', '_', '.'; no folders)"
            )
        base = folders[folder].resolve()
        target = base / name
        if target.is_symlink() or target.resolve().parent != base:
            raise PermissionError(f"{name}: a link out of {base}")
        data = _rebased(data, self.where, base)
        self.check_reads(data, target)
        text = self.document.text(data)
        preset = self.document.load(text, target)  # refuse to save what does not load
        del preset
        if target.exists() and not overwrite:
            raise FileExistsError(str(target))
        base.mkdir(parents=True, exist_ok=True)
        write_file(target, text.encode("utf-8"), overwrite=True)
        return target

    # --- the full render ----------------------------------------------------------------
    def start_render(self, data: Any, fmt: str, overwrite: bool) -> Path:
        if fmt not in RENDER_FORMATS:
            raise PermissionError(f"format {fmt[:20]!r}: one of {', '.join(RENDER_FORMATS)}")
        self.check_reads(data, self.where)
        preset = self.document.load(self.document.text(data))
        target = self.out_dir / f"{preset.name}.{fmt}"
        if target.exists() and not overwrite:
            raise FileExistsError(str(target))
        if not self._job_lock.acquire(blocking=False):
            raise _Busy("a render is running")
        total = len(preset.schedule(self.size))
        self.job = RenderJob("running", 0, total, str(target))
        threading.Thread(target=self._render, args=(preset, target), daemon=True).start()
        return target

    def _render(self, preset: Preset, target: Path) -> None:
        job, t0 = self.job, time.perf_counter()
        try:

            def counted():
                for frame in render_frames(preset, self.image):
                    yield frame
                    job.done += 1

            write_frames(
                counted(), [target], preset.fps, total=job.total, loop=preset.loop != "none"
            )
            job.state = "done"
        except MotionfxError as exc:
            job.state, job.error = "failed", str(exc)
        except Exception as exc:  # reported on the page, one line; the server stays up
            job.state, job.error = "failed", f"{type(exc).__name__}: {exc}"
        finally:
            job.seconds = time.perf_counter() - t0
            self._job_lock.release()


class _Busy(Exception):
    pass


def _rebased(data: Any, source: Path, folder: Path) -> Any:
    """``data`` with its relative ``sample`` and ``mask:`` paths made relative to ``folder``
    instead of the folder of ``source`` (the file the document was checked as), so that a
    copy saved elsewhere still finds its images."""
    old = source.parent.resolve()
    if old == folder or not isinstance(data, dict):
        return data

    def moved(value: str) -> str:
        if os.path.isabs(value):
            return value
        return Path(os.path.relpath(old / value, folder)).as_posix()

    data = json.loads(json.dumps(data))  # a copy: the page's document is not changed
    if isinstance(data.get("sample"), str):
        data["sample"] = moved(data["sample"])
    for name, value in mask_fields(data):
        parts = [int(p) if p.isdigit() else p for p in re.findall(r"[^.[\]]+", name)]
        node = data
        for part in parts[:-1]:
            node = node[part]
        node[parts[-1]] = moved(value)
    return data


def build_app(studio: Studio):
    """The Starlette application of ``studio`` (its routes and its checks)."""
    from starlette.applications import Starlette
    from starlette.requests import Request
    from starlette.responses import JSONResponse, Response
    from starlette.routing import Route

    static = resources.files("motionfx.studio") / "static"
    cookie = f"motionfx-studio-{studio.port}"

    def refuse(status: int, message: str) -> Response:
        return JSONResponse({"error": message}, status_code=status)

    class Guard:
        """Host, Origin, token and body size, before any route runs."""

        def __init__(self, app):
            self.app = app

        async def __call__(self, scope, receive, send):
            if scope["type"] != "http":
                if scope["type"] == "lifespan":
                    return await self.app(scope, receive, send)
                return
            request = Request(scope)
            problem = check(request)
            if problem is not None:
                return await refuse(*problem)(scope, receive, send)
            await self.app(scope, receive, send)

    def check(request) -> tuple[int, str] | None:
        allowed = {f"127.0.0.1:{studio.port}", f"localhost:{studio.port}"}
        host = request.headers.get("host", "")
        if host not in allowed:
            return 403, f"Host {host[:80]!r} refused: this server answers only to {sorted(allowed)}"
        origin = request.headers.get("origin")
        if origin is not None and origin not in {f"http://{h}" for h in allowed}:
            return 403, f"Origin {origin[:80]!r} refused: requests must come from the studio's page"
        if request.headers.get("sec-fetch-site") == "cross-site":
            return 403, "a cross-site request refused"
        given = (
            request.query_params.get("token")
            or request.headers.get("x-studio-token")
            or request.cookies.get(cookie)
            or ""
        )
        if not hmac.compare_digest(given.encode(), studio.token.encode()):
            return 403, "no valid token: open the URL the studio printed (it holds the token)"
        length = request.headers.get("content-length")
        if length is not None and (not length.isdigit() or int(length) > MAX_BODY):
            return 413, f"request body over {MAX_BODY} bytes"
        return None

    async def body(request) -> Any:
        chunks, size = [], 0
        async for chunk in request.stream():
            size += len(chunk)
            if size > MAX_BODY:
                raise _TooLarge()
            chunks.append(chunk)
        try:
            return json.loads(b"".join(chunks) or b"{}")
        except (ValueError, RecursionError):
            raise _BadJson() from None

    def guarded(handler):
        async def run(request):
            try:
                return await handler(request)
            except _TooLarge:
                return refuse(413, f"request body over {MAX_BODY} bytes")
            except _BadJson:
                return refuse(400, "the body is not JSON")
            except _Busy as exc:
                return refuse(503, str(exc))
            except PresetError as exc:
                return refuse(422, str(exc))
            except FileExistsError as exc:
                return JSONResponse({"exists": str(exc)}, status_code=409)
            except PermissionError as exc:
                return refuse(403, str(exc))
            except (MotionfxError, OutputError) as exc:
                return refuse(422, str(exc))
            except (KeyError, TypeError, ValueError) as exc:
                return refuse(400, f"bad request: {type(exc).__name__}: {str(exc)[:120]}")

        return run

    async def page(request):
        response = Response(
            (static / "index.html").read_bytes(),
            media_type="text/html",
            headers={"Cache-Control": "no-store", "Content-Security-Policy": _CSP},
        )
        response.set_cookie(cookie, studio.token, httponly=True, samesite="strict")
        return response

    async def asset(request):
        name = request.path_params["name"]
        if name not in _STATIC:
            return refuse(404, f"no such file {name[:80]!r}")
        path = static / name
        return Response(path.read_bytes(), media_type=_TYPES[Path(name).suffix])

    async def state(request):
        schema = json.loads(
            (resources.files("motionfx") / "data/presets/schema.json").read_text("utf-8")
        )
        doc = studio.document
        return JSONResponse(
            {
                "doc": doc.plain(),
                "schema": schema,
                "preset": str(doc.path) if doc.path else None,
                "name": doc.path.name if doc.path else "untitled.yaml",
                "folders": {k: str(v) for k, v in studio.folders().items()},
                "image": {"path": str(studio.image_path), "size": list(studio.size)},
                "methods": list(METHODS),
                "eases": list(EASES),
                "formats": list(RENDER_FORMATS),
                "max_preview": MAX_PREVIEW,
            }
        )

    def longest_of(value) -> int:
        longest = int(value)
        if not MIN_PREVIEW <= longest <= MAX_PREVIEW:
            raise ValueError(f"preview size {longest}: from {MIN_PREVIEW} to {MAX_PREVIEW}")
        return longest

    async def image(request):
        small = studio.small(longest_of(request.query_params.get("longest", MAX_PREVIEW)))
        ok, png = cv2.imencode(".png", small, [cv2.IMWRITE_PNG_COMPRESSION, 1])
        return Response(png.tobytes(), media_type="image/png")

    async def preview(request):
        from starlette.concurrency import run_in_threadpool

        req = await body(request)
        method = req.get("method") or None
        if method is not None and method not in METHODS:
            raise ValueError(f"method {str(method)[:20]!r}: one of {', '.join(METHODS)}")
        channel = str(req.get("channel", "main"))[:16]
        result = await run_in_threadpool(
            studio.preview,
            req["doc"],
            int(req.get("frame", 0)),
            longest_of(req.get("longest", MAX_PREVIEW)),
            method,
            channel,
            int(req.get("gen", 0)),
            req.get("encoding") == "rgba",
        )
        if result is None:
            return Response(status_code=204)
        pixels, info = result
        return Response(
            pixels,
            media_type="image/png" if info["encoding"] == "png" else "application/octet-stream",
            headers={"X-Studio-Info": json.dumps(info, separators=(",", ":"))},
        )

    async def save(request):
        from starlette.concurrency import run_in_threadpool

        req = await body(request)
        path = await run_in_threadpool(
            studio.save,
            req["doc"],
            str(req.get("folder", "out")),
            str(req.get("name", "")),
            bool(req.get("overwrite", False)),
        )
        return JSONResponse({"saved": str(path)})

    async def render(request):
        if request.method == "GET":
            return JSONResponse(studio.job.__dict__)
        req = await body(request)
        target = studio.start_render(
            req["doc"], str(req.get("format", "mp4")), bool(req.get("overwrite", False))
        )
        return JSONResponse({"output": str(target)}, status_code=202)

    routes = [
        Route("/", page),
        Route("/static/{name}", asset),
        Route("/api/state", guarded(state)),
        Route("/api/image", guarded(image)),
        Route("/api/preview", guarded(preview), methods=["POST"]),
        Route("/api/save", guarded(save), methods=["POST"]),
        Route("/api/render", guarded(render), methods=["GET", "POST"]),
    ]
    app = Starlette(routes=routes)
    return Guard(app)


class _TooLarge(Exception):
    pass


class _BadJson(Exception):
    pass


_CSP = (
    "default-src 'self'; img-src 'self' blob: data:; style-src 'self'; script-src 'self'; "
    "connect-src 'self'; frame-ancestors 'none'; form-action 'none'"
)


def bind(port: int) -> socket.socket:
    """A listening socket on 127.0.0.1:``port`` (0: a free port)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(("127.0.0.1", port))
    except OSError as exc:
        sock.close()
        raise OutputError(f"port {port}: cannot listen on 127.0.0.1 ({exc.strerror})") from None
    sock.listen(64)
    return sock


def url(studio: Studio) -> str:
    """The page's address with its token."""
    return f"http://127.0.0.1:{studio.port}/?token={studio.token}"


def serve(studio: Studio, sock: socket.socket, ready=None) -> None:
    """Serve ``studio`` on the bound ``sock`` until Ctrl-C (or SIGTERM); ``ready()`` is called
    once the server listens."""
    import uvicorn

    studio.port = sock.getsockname()[1]
    config = uvicorn.Config(
        build_app(studio),
        log_level="warning",
        access_log=False,
        limit_concurrency=32,
        timeout_keep_alive=5,
        h11_max_incomplete_event_size=64 * 1024,
        lifespan="off",
    )
    server = uvicorn.Server(config)
    if ready is not None:
        original = server.startup

        async def startup(sockets=None):
            await original(sockets=sockets)
            ready()

        server.startup = startup  # type: ignore[method-assign]
    server.run(sockets=[sock])
