"""motionfx studio: its refusals over raw HTTP, saving (bytes, comments, overwrite), the
preview against the engine's render of the saved file, mask regions, stale previews, the extra.
``--open`` and Ctrl-C, on a real ``motionfx studio`` process, are checked by
``tests/browser/studio_check.py`` (``make test-browser``).

The server runs in a thread of the test process (uvicorn on a port the OS picks, 127.0.0.1) and
is stopped at the end; one zoom-in server is shared by the tests that only send it requests
(its document and stale-request state put back before each), the others start their own. Every
socket has a timeout.
"""

from __future__ import annotations

import json
import os
import socket
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")
pytest.importorskip("ruamel.yaml")

from motionfx import load_preset, render, resolve_preset  # noqa: E402
from motionfx.studio.document import StudioDocument  # noqa: E402
from motionfx.studio.server import MAX_BODY, Studio, bind, build_app, preview_size  # noqa: E402


class Running:
    """A studio served in a thread, stopped on exit."""

    def __init__(self, preset: str | Path, out: Path, *, copy_to: Path | None = None):
        import uvicorn

        found = resolve_preset(preset)
        path = found.path
        if copy_to is not None:  # a user's preset: its folder is writable
            copy_to.mkdir(parents=True, exist_ok=True)
            text = path.read_text().replace("../samples/", f"{found.sample.parent.as_posix()}/")
            path = copy_to / path.name
            path.write_text(text)
        self.path = path
        self.original = path.read_bytes()
        bundled = copy_to is None and not isinstance(preset, Path)
        self.studio = Studio(StudioDocument.read(path), found.sample, out, bundled=bundled)
        self.clean = self.studio.document.plain()
        self.sock = bind(0)
        self.port = self.studio.port = self.sock.getsockname()[1]
        config = uvicorn.Config(build_app(self.studio), log_level="warning", lifespan="off")
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(
            target=self.server.run, kwargs={"sockets": [self.sock]}, daemon=True
        )

    def __enter__(self) -> Running:
        self.thread.start()
        deadline = time.monotonic() + 20
        while not self.server.started:
            assert time.monotonic() < deadline, "the studio did not start within 20 s"
            time.sleep(0.02)
        return self

    def __exit__(self, *exc) -> None:
        self.server.should_exit = True
        self.thread.join(10)
        self.sock.close()

    def raw(self, request: bytes) -> tuple[int, dict[str, str], bytes]:
        """Send raw bytes; (status, headers, body) of the answer."""
        # the first render of a process may compile kernels: a minute at worst on a loaded machine
        with socket.create_connection(("127.0.0.1", self.port), timeout=120) as s:
            data = b""
            try:  # a refusal may come, and the connection close, before the body is sent
                s.sendall(request)
            except (BrokenPipeError, ConnectionResetError):
                pass
            try:
                while chunk := s.recv(65536):
                    data += chunk
            except ConnectionResetError:
                pass
        assert data, "no answer"
        head, _, body = data.partition(b"\r\n\r\n")
        lines = head.decode("latin-1").split("\r\n")
        headers = dict(line.split(": ", 1) for line in lines[1:] if ": " in line)
        return int(lines[0].split()[1]), {k.lower(): v for k, v in headers.items()}, body

    def request(
        self,
        method: str,
        target: str,
        body: bytes | None = None,
        *,
        token: bool = True,
        host: str | None = None,
        extra: str = "",
    ):
        if token:
            target += ("&" if "?" in target else "?") + f"token={self.studio.token}"
        host = host or f"127.0.0.1:{self.port}"
        head = f"{method} {target} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n{extra}"
        if body is not None:
            head += f"Content-Type: application/json\r\nContent-Length: {len(body)}\r\n"
        return self.raw(head.encode() + b"\r\n" + (body or b""))

    def post(self, target: str, payload, **kw):
        status, headers, body = self.request("POST", target, json.dumps(payload).encode(), **kw)
        return status, headers, body

    def doc(self):
        status, _, body = self.request("GET", "/api/state")
        assert status == 200
        return json.loads(body)["doc"]

    def reset(self) -> Running:
        """The document as read, no stale-request state, no preset cached."""
        self.studio.document.update(self.clean)
        self.studio._latest.clear()
        self.studio._loaded = None
        return self


@pytest.fixture(scope="module")
def _shared(tmp_path_factory):
    with Running("zoom-in", tmp_path_factory.mktemp("shared") / "out") as running:
        yield running


@pytest.fixture
def studio(_shared):
    return _shared.reset()


def test_the_page_and_the_api_want_the_token(studio):
    assert studio.request("GET", "/")[0] == 200
    assert studio.request("GET", "/api/state")[0] == 200
    for target in ("/", "/api/state", "/static/studio.js", "/api/image"):
        status, _, body = studio.request("GET", target, token=False)
        assert status == 403, target
        assert b"token" in body
    status, _, _ = studio.request("GET", "/api/state?token=" + "x" * 43, token=False)
    assert status == 403
    # the cookie the page sets is a token too
    _, headers, _ = studio.request("GET", "/")
    cookie = headers["set-cookie"].split(";")[0]
    status, _, _ = studio.request("GET", "/api/state", token=False, extra=f"Cookie: {cookie}\r\n")
    assert status == 200


def test_a_foreign_host_is_refused_even_with_the_token(studio):
    for host in ("evil.example", f"evil.example:{studio.port}", "127.0.0.1", "127.0.0.1:1"):
        status, _, body = studio.request("GET", "/api/state", host=host)
        assert status == 403, host
        assert b"Host" in body
    assert studio.request("GET", "/api/state", host=f"localhost:{studio.port}")[0] == 200


def test_a_foreign_origin_is_refused(studio):
    doc = studio.doc()
    for origin in ("http://evil.example", f"http://evil.example:{studio.port}", "null"):
        status, _, body = studio.post(
            "/api/preview", {"doc": doc, "frame": 1}, extra=f"Origin: {origin}\r\n"
        )
        assert status == 403, origin
        assert b"Origin" in body
    status, _, _ = studio.post(
        "/api/preview",
        {"doc": doc, "frame": 1},
        extra=f"Origin: http://127.0.0.1:{studio.port}\r\n",
    )
    assert status == 200
    status, _, _ = studio.post(
        "/api/preview", {"doc": doc, "frame": 1}, extra="Sec-Fetch-Site: cross-site\r\n"
    )
    assert status == 403


def test_paths_out_of_the_folders_are_refused(studio, tmp_path):
    doc = studio.doc()
    for name in ("../evil.yaml", "sub/evil.yaml", "/tmp/evil.yaml", "..", "evil.txt", ".x.yaml"):
        status, _, body = studio.post("/api/save", {"doc": doc, "folder": "out", "name": name})
        assert status == 403, (name, body)
    # a bundled preset's folder is not written
    status, _, _ = studio.post("/api/save", {"doc": doc, "folder": "preset", "name": "z.yaml"})
    assert status == 403
    for target in ("/static/../server.py", "/static/..%2Fserver.py", "/static/document.py"):
        assert studio.request("GET", target)[0] in (403, 404), target
    out = studio.studio.out_dir
    assert not list(out.parent.rglob("evil*")) and not list(out.parent.rglob("*.yaml"))


def test_oversized_bodies_are_refused(studio):
    head = (
        f"POST /api/preview?token={studio.studio.token} HTTP/1.1\r\nHost: 127.0.0.1:"
        f"{studio.port}\r\nConnection: close\r\nContent-Length: {MAX_BODY + 1}\r\n\r\n"
    )
    assert studio.raw(head.encode() + b"{}")[0] == 413  # refused before the body is read
    big = json.dumps({"doc": {"description": "x" * (MAX_BODY + 10)}}).encode()
    assert studio.request("POST", "/api/preview", big)[0] == 413
    # chunked, no length announced: counted while read
    chunk = b"x" * 65536
    chunks = b"".join(b"%x\r\n%s\r\n" % (len(chunk), chunk) for _ in range(5)) + b"0\r\n\r\n"
    head = (
        f"POST /api/preview?token={studio.studio.token} HTTP/1.1\r\nHost: 127.0.0.1:"
        f"{studio.port}\r\nConnection: close\r\nTransfer-Encoding: chunked\r\n\r\n"
    )
    assert studio.raw(head.encode() + chunks)[0] == 413
    # nested JSON beyond any preset's depth: a one-line refusal, not a recursion
    deep = {"doc": json.loads("[" * 40 + "]" * 40)}
    assert studio.post("/api/preview", deep)[0] in (400, 422)


def test_the_loaders_error_comes_back_in_one_line(studio):
    doc = studio.doc()
    doc["frames"][1]["x"]["u1"] = 5
    status, _, body = studio.post("/api/preview", {"doc": doc, "frame": 0})
    assert status == 422
    error = json.loads(body)["error"]
    assert "field 'frames[1].x.u1'" in error and "\n" not in error
    assert str(studio.path) in error  # the preset's own path, not the studio's temporary file
    line = 1 + next(
        i for i, t in enumerate(studio.original.decode().splitlines()) if "u1: 0.031" in t
    )
    assert f"{studio.path}:{line}:" in error  # and the line of the file (not of a quick dump)


def test_unedited_save_is_byte_identical_and_an_edit_keeps_comments(tmp_path):
    with Running("beating-heart", tmp_path / "out", copy_to=tmp_path / "mine") as s:
        doc = s.doc()
        # beating-heart's polygon is a wrapped flow sequence, which ruamel.yaml would re-wrap
        status, _, body = s.post(
            "/api/save", {"doc": doc, "folder": "preset", "name": s.path.name, "overwrite": True}
        )
        assert status == 200, body
        assert s.path.read_bytes() == s.original
        doc["frames"][1]["x"]["x_U"] = 140
        status, _, body = s.post("/api/save", {"doc": doc, "folder": "preset", "name": "e.yaml"})
        assert status == 200, body
        edited = (tmp_path / "mine" / "e.yaml").read_text()
        old = s.original.decode()
        comments = [line.split("#", 1)[1] for line in old.splitlines() if "#" in line]
        assert all(c in edited for c in comments)
        keys = [line.split(":")[0] for line in old.splitlines() if line[:1].isalpha()]
        assert [line.split(":")[0] for line in edited.splitlines() if line[:1].isalpha()] == keys
        assert len(edited.splitlines()) <= len(old.splitlines())
        preset = load_preset(tmp_path / "mine" / "e.yaml")
        assert preset.layers[0].keyframes[1].x.fixed_point == 140
        # an existing file: refused until the page confirms
        status, _, body = s.post("/api/save", {"doc": doc, "folder": "preset", "name": "e.yaml"})
        assert status == 409 and "exists" in json.loads(body)


def test_the_preview_is_the_render_of_the_saved_file_bit_for_bit(tmp_path):
    out = tmp_path / "out"
    with Running("both-eyes", out) as s:
        doc = s.doc()
        doc["layers"][0]["region"] = {"ellipse": [90, 140, 30, 20], "feather": 3}
        doc["layers"][0]["frames"][1]["x"]["x_U"] = 95
        doc["layers"][1]["frames"].insert(1, {"at": 0.25, "x": {"u1": -0.2, "x_U": 150}})
        doc["layers"][1]["frames"][2]["ease"] = "in-out"
        doc["layers"][1]["frames"][2]["at"] = 0.5
        del doc["layers"][1]["frames"][0]["tween"]
        status, headers, png = s.post("/api/preview", {"doc": doc, "frame": 4, "longest": 200})
        assert status == 200, png
        preview = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_UNCHANGED)
        w, h = preview_size(s.studio.size, 200)
        assert preview.shape[:2] == (h, w)
        status, _, body = s.post("/api/save", {"doc": doc, "folder": "out", "name": "b.yaml"})
        assert status == 200, body
        info = json.loads(headers["x-studio-info"])
        assert info["layers"][1]["keyframes"][1] == {"frame": 3, "ease": "linear"}
    saved = out / "b.yaml"
    assert load_preset(saved).layers[1].keyframes[2].ease == "in-out"  # the sample was rebased
    render(saved, output=tmp_path / "f4.png", frame=4, size=(w, h))
    engine = cv2.imread(str(tmp_path / "f4.png"), cv2.IMREAD_UNCHANGED)
    assert np.array_equal(preview, engine)
    assert not np.array_equal(preview, s.studio.small(200))  # the frame moved


def test_the_render_button_writes_the_output_with_its_progress(studio):
    import av

    doc = studio.doc()
    status, _, body = studio.post("/api/render", {"doc": doc, "format": "gif"})
    assert status == 202, body
    target = Path(json.loads(body)["output"])
    assert target == studio.studio.out_dir / "zoom-in.gif"
    deadline = time.monotonic() + 60
    while True:
        job = json.loads(studio.request("GET", "/api/render")[2])
        if job["state"] != "running":
            break
        assert time.monotonic() < deadline, job
        time.sleep(0.1)
    assert job["state"] == "done" and job["done"] == job["total"] == 16, job
    with av.open(str(target)) as container:
        assert sum(1 for _ in container.decode(video=0)) == 16  # FFmpeg's count
    status, _, body = studio.post("/api/render", {"doc": doc, "format": "gif"})
    assert status == 409  # exists: the page asks first
    assert studio.post("/api/render", {"doc": doc, "format": "exe"})[0] == 403


def test_a_stale_preview_is_dropped(studio):
    doc = studio.doc()
    assert studio.studio.preview(doc, 2, 128, None, "main", 5) is not None
    assert studio.studio.preview(doc, 2, 128, None, "main", 4) is None  # older than 5
    assert studio.studio.preview(doc, 2, 128, None, "beside", 1) is not None  # its own channel


def test_without_the_extra_it_says_how_to_install_it(monkeypatch, capsys):
    import motionfx.cli.studio as cli_studio
    from motionfx.cli import main

    monkeypatch.setattr(cli_studio, "STUDIO_MODULES", ("no_such_module_for_the_studio",))
    assert main(["studio", "zoom-in"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "motionfx: error: motionfx studio needs no_such_module_for_the_studio: "
        "pip install 'motionfx[studio]'"
    ]


def _mask_preset(folder: Path) -> Path:
    """both-eyes in a user's folder, its left eye's region a mask image in masks/ beside it."""
    found = resolve_preset("both-eyes")
    (folder / "masks").mkdir(parents=True)
    mask = np.zeros((240, 240), np.uint8)
    cv2.ellipse(mask, (84, 239 - 141), (17, 10), 0, 0, 360, 255, -1)  # row 98: y up
    cv2.imwrite(str(folder / "masks" / "left.png"), mask)
    text = found.path.read_text().replace("../samples/", f"{found.sample.parent.as_posix()}/")
    old = "region: {ellipse: [84, 141, 17, 10], feather: 5}"
    assert old in text
    path = folder / "both-eyes.yaml"
    path.write_text(text.replace(old, "region: {mask: masks/left.png, feather: 3}"))
    return path


def test_a_mask_region_is_previewed_and_its_path_kept_right_on_save(tmp_path):
    path = _mask_preset(tmp_path / "mine")
    out = tmp_path / "out"
    with Running(path, out) as s:
        doc = s.doc()
        assert doc["layers"][0]["region"]["mask"] == "masks/left.png"
        doc["layers"][0]["frames"][1]["x"]["x_U"] = 90
        status, headers, png = s.post("/api/preview", {"doc": doc, "frame": 4, "longest": 200})
        assert status == 200, png
        preview = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_UNCHANGED)
        for folder, name in (("out", "m.yaml"), ("preset", "m.yaml")):
            status, _, body = s.post("/api/save", {"doc": doc, "folder": folder, "name": name})
            assert status == 200, body
        # without its mask the layer covers the whole frame: another picture
        unmasked = json.loads(json.dumps(doc))
        del unmasked["layers"][0]["region"]
        status, _, other = s.post("/api/preview", {"doc": unmasked, "frame": 4, "longest": 200})
        assert status == 200 and other != png
    h, w = preview.shape[:2]
    moved = os.path.relpath(tmp_path / "mine" / "masks" / "left.png", out)
    assert f"mask: {moved}" in (out / "m.yaml").read_text()  # rebased beside the copy
    assert "mask: masks/left.png" in (tmp_path / "mine" / "m.yaml").read_text()
    for saved in (out / "m.yaml", tmp_path / "mine" / "m.yaml"):
        assert load_preset(saved).layers[0].region.path == tmp_path / "mine/masks/left.png"
        render(saved, output=tmp_path / "f4.png", frame=4, size=(w, h))
        assert np.array_equal(preview, cv2.imread(str(tmp_path / "f4.png"), cv2.IMREAD_UNCHANGED))


def test_a_mask_outside_the_studios_folders_is_refused_before_it_is_read(tmp_path):
    path = _mask_preset(tmp_path / "mine")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "m.png").write_bytes((tmp_path / "mine/masks/left.png").read_bytes())
    (tmp_path / "mine" / "link.png").symlink_to(elsewhere / "m.png")
    with Running(path, tmp_path / "out") as s:
        doc = s.doc()
        for value in ("../elsewhere/m.png", str(elsewhere / "m.png"), "link.png"):
            doc["layers"][1]["region"] = {"mask": value}
            status, _, body = s.post("/api/preview", {"doc": doc, "frame": 4, "longest": 64})
            assert status == 422, (value, body)
            error = json.loads(body)["error"]
            assert "outside the folders the studio reads" in error and "\n" not in error
            assert f"{path}:" in error and "field 'layers[1].region.mask'" in error
            line = int(error.split(f"{path}:")[1].split(":")[0])
            assert "mask:" in s.studio.document.text().splitlines()[line - 1]
            for route, extra in (
                ("/api/save", {"folder": "out", "name": "x.yaml"}),
                ("/api/render", {"format": "gif"}),
            ):
                status, _, body = s.post(route, {"doc": doc, **extra})
                assert status == 422 and b"outside the folders" in body, (route, body)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", ["pan-across", "spin"])
def test_a_camera_or_affine_presets_preview_is_its_render_at_that_size(tmp_path, name):
    from motionfx.io import read_image
    from motionfx.studio.server import render_preview, resized

    # camera moves (issue 21): views of the full input; rotate (issue 22): the 2D affine filter
    preset = resolve_preset(name)
    image = read_image(preset.sample)
    size = preview_size((image.shape[1], image.shape[0]), 320)
    out, _ = render_preview(preset, resized(image, size), 3, full=image)
    assert not np.array_equal(out, resized(image, size))  # frame 3 moves
    render(preset, output=tmp_path / "f3.png", frame=3, size=size)
    assert np.array_equal(out, cv2.imread(str(tmp_path / "f3.png"), cv2.IMREAD_UNCHANGED))
