#!/usr/bin/env python3
"""``make test-browser``: motionfx studio driven in the system's headless Chromium (Playwright).

Starts ``motionfx studio both-eyes --open`` as a user would (its web browser, ``$BROWSER``, a
script that records what it is asked to open: the printed URL with its token, once, nothing
else), opens its printed URL and, with the mouse:
selects the left eye's second keyframe and drags its fixed point, draws an ellipse region on the
right eye's layer, scrubs to frame 3, adds a keyframe there and sets its easing to ``in-out``,
puts the exact warp beside the preview; then checks that the preview changed; undoes the four
edits with Ctrl-Z (the document is the file's again, the preview the engine's render of the
bundled preset, a fifth Ctrl-Z does nothing) and redoes them with Ctrl-Shift-Z (the preview is
the edited one again, bit for bit); saves the YAML, loads it with the loader, and compares the
page's preview, bit for bit, with the engine's render of the saved file at the preview's size
(``motionfx.render(..., frame=k, size=...)``). Then, on ``motionfx studio spin`` (a rotate
keyframe, eq. 16), drags the ring of the rotation's centre and compares the preview with the
render of the saved file, bit for bit. Both studios are stopped with Ctrl-C (SIGINT): exit
status 130 and one line, ``motionfx: interrupted``.
``--screenshot FILE`` keeps a picture of the page (the README's).

Usage: ``studio_check.py [--screenshot FILE] [--browser PATH] [--timeout S]``.
"""

from __future__ import annotations

import argparse
import base64
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_playback  # noqa: E402 - a sibling script: find_browser

ROOT = Path(__file__).resolve().parents[2]
#: Chromium as root in a container, quiet and without network of its own.
FLAGS = [
    "--no-sandbox",
    "--headless",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]

_BLOB = """async (what) => {
  let bytes;
  if (what === 'beside') {
    const blob = await (await fetch(document.getElementById('besideimg').src)).blob();
    bytes = new Uint8Array(await blob.arrayBuffer());
  } else {  // the preview canvas's pixels, RGBA
    const canvas = document.getElementById('preview');
    const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height);
    bytes = new Uint8Array(data.data.buffer);
    return [canvas.width, canvas.height, b64(bytes)];
  }
  return [0, 0, b64(bytes)];
  function b64(bytes) {
    let text = '';
    for (let i = 0; i < bytes.length; i += 8192) text += String.fromCharCode(...bytes.subarray(i, i + 8192));
    return btoa(text);
  }
}"""
_SETTLED = (
    "() => window.studio.ready && !window.studio.inflight && !window.studio.dirty"
    " && window.studio.pending.length === 0 && window.studio.previews > 0"
)


def start_studio(
    preset: str, out: Path, extra: list[str] = (), env: dict[str, str] | None = None
) -> tuple[subprocess.Popen, str]:
    """``motionfx studio PRESET -o OUT``, and the URL it printed (within 120 s)."""
    env = dict(
        os.environ if env is None else env,
        PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
    )
    proc = subprocess.Popen(
        [sys.executable, "-m", "motionfx", "studio", preset, "-o", str(out), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=out.parent,
    )
    deadline = time.monotonic() + 120
    import selectors

    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    while time.monotonic() < deadline:
        if sel.select(timeout=1):
            line = proc.stdout.readline()
            if line.startswith("motionfx studio: http://127.0.0.1:"):
                return proc, line.split(": ", 1)[1].strip()
            if not line:
                break
    proc.kill()
    raise RuntimeError(f"the studio printed no URL: {proc.stderr.read()[-500:]}")


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(2)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def stopped_by_ctrl_c(proc: subprocess.Popen) -> None:
    """Ctrl-C (SIGINT) to a running studio: it ends within 30 s with status 130 and says so
    in one line, ``motionfx: interrupted`` (a kernel compile notice aside)."""
    assert proc.poll() is None, f"the studio ended by itself ({proc.returncode})"
    proc.send_signal(2)
    try:
        _, err = proc.communicate(timeout=30)
    finally:
        stop(proc)
    lines = [line for line in err.strip().splitlines() if "compiling" not in line]
    assert proc.returncode == 130 and lines == ["motionfx: interrupted"], (proc.returncode, err)


def recording_browser(folder: Path) -> tuple[dict[str, str], Path]:
    """An environment whose ``$BROWSER`` (Python's webbrowser) is a script that appends what it
    is asked to open to a file, and that file."""
    record = folder / "opened.txt"
    script = folder / "browser.py"
    script.write_text(
        f"#!{sys.executable}\nimport sys\n"
        f"with open({str(record)!r}, 'a') as f:\n    f.write(repr(sys.argv[1:]) + '\\n')\n"
    )
    script.chmod(0o755)
    return dict(os.environ, BROWSER=str(script)), record


def canvas(found) -> np.ndarray:
    """The preview canvas's pixels (width, height, base64 RGBA) as a BGR image."""
    w, h, data = found
    rgba = np.frombuffer(base64.b64decode(data), np.uint8).reshape(h, w, 4)
    assert (rgba[..., 3] == 255).all(), "the preview is opaque"
    return np.ascontiguousarray(rgba[..., 2::-1])


def drag(page, x0: float, y0: float, x1: float, y1: float, steps: int = 8) -> None:
    page.mouse.move(x0, y0)
    page.mouse.down()
    page.mouse.move(x1, y1, steps=steps)
    page.mouse.up()


def check_center(browser, tmp: Path, timeout: float) -> str:
    """The rotate centre's ring on spin: dragged, the preview changes and is the render of the
    saved file. Returns what was seen; raises AssertionError."""
    from motionfx import load_preset, render

    out = tmp / "spin-out"
    proc, url = start_studio("spin", out)
    try:
        page = browser.new_page(viewport={"width": 1400, "height": 900})
        page.set_default_timeout(timeout * 1000)
        page.goto(url)
        page.wait_for_function(_SETTLED, timeout=600_000)
        page.click('.marker[data-layer="0"][data-key="1"]')
        page.evaluate("() => setFrame(3)")
        page.wait_for_function(_SETTLED)
        first = canvas(page.evaluate(_BLOB, "main"))
        ring = page.locator("#center").bounding_box()
        assert ring is not None, "no ring for the rotate centre"
        x, y = ring["x"] + ring["width"] / 2, ring["y"] + 1.5  # on its stroke, at the top
        drag(page, x, y, x + 30, y + 15)
        page.wait_for_function(_SETTLED)
        center = page.evaluate("() => window.studio.doc.frames[1].center")
        assert isinstance(center, list) and abs(center[0] - 93.5) < 2, center  # 63.5 + 30
        shown = canvas(page.evaluate(_BLOB, "main"))
        changed = int((shown != first).any(axis=-1).sum())
        assert changed > 0, "the preview did not change"
        page.fill("#savename", "spin-center.yaml")
        page.select_option("#savefolder", "out")
        page.click("#save")
        page.wait_for_function(
            "() => document.getElementById('savemsg').textContent.startsWith('saved')"
        )
        page.close()
        stopped_by_ctrl_c(proc)
    finally:
        stop(proc)
    saved = out / "spin-center.yaml"
    affine = load_preset(saved).keyframes[1].affine
    assert affine is not None and list(affine.center or ()) == center, affine
    h, w = shown.shape[:2]
    render(saved, output=tmp / "spin3.png", frame=3, size=(w, h))
    engine = cv2.imread(str(tmp / "spin3.png"), cv2.IMREAD_UNCHANGED)
    assert np.array_equal(engine, shown), "the spin preview is not the render of its file"
    return f"rotate centre dragged to {center}: {changed} pixels changed, = the render"


def check_center_in_a_browser(browser_path: str, tmp: Path, timeout: float) -> str:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=browser_path, args=FLAGS)
        try:
            return check_center(browser, tmp, timeout)
        finally:
            browser.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--screenshot", type=Path, help="keep a screenshot of the page here")
    parser.add_argument("--browser", help="the Chromium binary (default: $CHROMIUM, then PATH)")
    parser.add_argument("--timeout", type=float, default=120.0, help="per browser step, s")
    args = parser.parse_args(argv)
    browser_path = check_playback.find_browser(args.browser)
    if browser_path is None:
        print("studio-check: no Chromium found (apt-get install chromium)", file=sys.stderr)
        return 2
    from playwright.sync_api import sync_playwright

    from motionfx import load_preset, render

    with tempfile.TemporaryDirectory(prefix="motionfx-studio-check-") as tmp:
        out = Path(tmp) / "out"
        env, record = recording_browser(Path(tmp))
        proc, url = start_studio("both-eyes", out, ["--open"], env)
        try:
            assert "?token=" in url and len(url.split("?token=")[1]) >= 40, url
            deadline = time.monotonic() + 60
            while not (record.exists() and record.read_text().endswith("\n")):
                assert time.monotonic() < deadline, "--open started no browser within 60 s"
                time.sleep(0.05)
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=browser_path, args=FLAGS)
                page = browser.new_page(viewport={"width": 1400, "height": 900})
                page.set_default_timeout(args.timeout * 1000)
                page.on("dialog", lambda dialog: dialog.accept())
                page.on(
                    "pageerror",
                    lambda exc: print(f"studio-check: page error: {exc}", file=sys.stderr),
                )
                page.goto(url)
                # the first preview waits for the kernels (compiled once per machine, minutes)
                page.wait_for_function(_SETTLED, timeout=600_000)
                first = canvas(page.evaluate(_BLOB, "main"))
                original = page.evaluate("() => JSON.stringify(window.studio.doc)")

                # 1. the left eye's second keyframe; drag its fixed point 30 px right, 12 up
                page.click('.marker[data-layer="0"][data-key="1"]')
                handle = page.locator("#fixedpoint").bounding_box()
                assert handle is not None, "no fixed-point handle"
                cx, cy = handle["x"] + handle["width"] / 2, handle["y"] + handle["height"] / 2
                before = page.evaluate("() => window.studio.doc.layers[0].frames[1].x.x_U")
                drag(page, cx, cy, cx + 30, cy - 12)
                after = page.evaluate("() => window.studio.doc.layers[0].frames[1].x.x_U")
                assert after > before + 10, (before, after)

                # 2. an ellipse region on the right eye's layer, drawn corner to corner
                page.click('.marker[data-layer="1"][data-key="0"]')
                page.select_option("#tool", "ellipse")
                box = page.locator("#marks").bounding_box()
                assert box is not None
                drag(
                    page,
                    box["x"] + 0.55 * box["width"],
                    box["y"] + 0.30 * box["height"],
                    box["x"] + 0.85 * box["width"],
                    box["y"] + 0.52 * box["height"],
                )
                region = page.evaluate("() => window.studio.doc.layers[1].region")
                assert list(region) == ["ellipse", "feather"], region
                page.select_option("#tool", "select")

                # 3. scrub to frame 3, add a keyframe there, ease in-out
                page.evaluate(
                    "() => { const s = document.getElementById('scrub'); s.value = '3';"
                    " s.dispatchEvent(new Event('input')); }"
                )
                page.wait_for_function(_SETTLED)
                page.click("#addkey")
                page.wait_for_selector('[data-path="layers[1].frames[1].ease"]')
                page.select_option('[data-path="layers[1].frames[1].ease"]', "in-out")
                page.select_option("#beside", "exact")
                page.wait_for_function(_SETTLED)
                page.wait_for_function(
                    "() => document.getElementById('besidecap').textContent.startsWith('exact')"
                )
                doc_frame = page.evaluate("() => window.studio.frame")
                shown = canvas(page.evaluate(_BLOB, "main"))
                assert shown.shape == first.shape
                changed = int((shown != first).any(axis=-1).sum())
                assert changed > 0, "the preview did not change"
                assert page.locator("#error").inner_text() == ""

                if args.screenshot:
                    page.check("#arrows")
                    page.screenshot(path=str(args.screenshot))
                held = page.evaluate("() => window.studio.doc.layers[1].frames[1]")
                assert "x" in held and "y" in held, held  # the motion of frame 3, held

                # 4. undo the four edits (a drag is one), then redo them
                edited = page.evaluate("() => JSON.stringify(window.studio.doc)")
                page.click("#layername")  # the focus out of the panel's fields
                for _ in range(4):
                    assert page.is_enabled("#undo")
                    page.keyboard.press("Control+z")
                page.wait_for_function(_SETTLED)
                assert page.evaluate("() => JSON.stringify(window.studio.doc)") == original
                assert not page.is_enabled("#undo") and page.is_enabled("#redo")
                undone = canvas(page.evaluate(_BLOB, "main"))
                page.keyboard.press("Control+z")  # nothing left to undo
                for _ in range(4):
                    page.keyboard.press("Control+Shift+z")
                page.wait_for_function(_SETTLED)
                assert page.evaluate("() => JSON.stringify(window.studio.doc)") == edited
                assert not page.is_enabled("#redo")
                redone = canvas(page.evaluate(_BLOB, "main"))
                assert np.array_equal(redone, shown), "the redone preview is not the edited one"

                # 5. save, confirm the overwrite on a second save, and load it with the loader
                page.fill("#savename", "studio-check.yaml")
                page.select_option("#savefolder", "out")
                page.click("#save")
                page.wait_for_function(
                    "() => document.getElementById('savemsg').textContent.startsWith('saved')"
                )
                page.evaluate("() => document.getElementById('savemsg').textContent = ''")
                page.click("#save")  # exists: the page asks, the test's handler accepts
                page.wait_for_function(
                    "() => document.getElementById('savemsg').textContent.startsWith('saved')"
                )
                page.close()
                browser.close()
            stopped_by_ctrl_c(proc)
            rotated = check_center_in_a_browser(browser_path, Path(tmp), args.timeout)
        finally:
            stop(proc)
        opened = record.read_text().splitlines()
        assert opened == [repr([url])], opened  # the printed URL, once, nothing else
        saved = out / "studio-check.yaml"
        preset = load_preset(saved)
        layer = preset.layers[1]
        assert layer.region is not None and layer.region.shape == "ellipse", layer.region
        assert [k.ease for k in layer.keyframes][1] == "in-out", layer.keyframes
        assert abs(preset.layers[0].keyframes[1].x.fixed_point - after) < 1e-9
        h, w = shown.shape[:2]
        for source, picture in (("both-eyes", undone), (saved, shown)):
            still = Path(tmp) / "frame.png"
            render(source, output=still, frame=doc_frame, size=(w, h))
            engine = cv2.imread(str(still), cv2.IMREAD_UNCHANGED)
            if not np.array_equal(engine, picture):
                print(
                    f"studio-check: FAILED: the preview of frame {doc_frame} differs from the "
                    f"render of {source} in {int((engine != picture).any(axis=-1).sum())} "
                    "pixels",
                    file=sys.stderr,
                )
                return 1
    print(
        f"studio-check: ok: fixed point dragged {before} -> {after}, ellipse drawn, keyframe "
        f"added with ease in-out, the four undone and redone; preview of frame {doc_frame} "
        f"({w}x{h}) changed in {changed} pixels and equals the engine's render of the saved "
        f"YAML bit for bit (undone: of the bundled preset); {rotated}; --open opened the "
        "printed URL once; Ctrl-C stopped both studios in one line, status 130"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
