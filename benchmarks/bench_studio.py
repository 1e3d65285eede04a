#!/usr/bin/env python3
"""The studio's live preview, measured in the browser: from an edit to its frame on the page.

``motionfx studio PRESET -i IMAGE`` on a 640x360 image (the bundled launch.png enlarged), driven
in the system's headless Chromium by Playwright. The page times every edit itself
(``performance.now()`` when the edit is made, and when the preview that contains it has been
decoded into the page: ``window.studio.latencies``). Two ways of editing, per preset:

- ``isolated``: one edit (the fixed point moved 0.5 px), then wait for its frame; repeated
  (``engine``: of those, the time the server spent in the filter and the layers; ``server``:
  its whole preview, the merge, the loader and the pixels' conversion included);
- ``drag``: the fixed-point handle dragged with the mouse, one move every 16 ms (60 Hz), so
  that edits come faster than frames: the page sends the latest state when the previous
  request returns and drops the states in between (each edit's latency is to the first frame
  that contains it).

Target (issue 27): p50 <= 100 ms, p95 <= 250 ms at 640x360. The machine is shared: the load
average is printed beside the figures.

First, in this process, the loader's part of every edit, as ratios measured in the same run:
the document written to a temporary file and loaded from it (PyYAML's Python composer; the
studio's first round) against the data given to the loader (``preset_from_dict(..., path=)``,
libyaml; what the studio does now), and the frame's pixels as a copy (``tobytes``) against a
view. Usage: ``bench_studio.py [--runs N] [--edits N] [--loader-only]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "browser"))
import check_playback  # noqa: E402 - find_browser
import studio_check  # noqa: E402 - start_studio, stop, FLAGS

SIZE = (640, 360)
#: (preset, the keyframe whose fixed point is edited: layer index or None, keyframe index)
CASES = [("zoom-in", None, 1), ("both-eyes", 0, 1)]


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(q / 100 * (len(ordered) - 1))))]


def run_case(page, layer, key, edits: int) -> dict[str, list[float]]:
    frames = "window.studio.doc" + (f".layers[{layer}]" if layer is not None else "") + ".frames"
    page.evaluate("() => setFrame(8 % window.studio.info.frames)")
    page.wait_for_function(studio_check._SETTLED)
    if layer is not None:
        page.click(f'.marker[data-layer="{layer}"][data-key="{key}"]')
    else:
        page.click(f'.marker[data-layer="0"][data-key="{key}"]')
    out: dict[str, list[float]] = {}
    # isolated edits
    page.evaluate(
        "() => { const s = window.studio; s.latencies = []; s.serverMs = []; s.totalMs = []; }"
    )
    for i in range(edits):
        step = 0.5 if i % 2 == 0 else -0.5
        page.evaluate(f"() => {{ {frames}[{key}].x.x_U += {step}; edited(); }}")
        page.wait_for_function(studio_check._SETTLED)
    out["isolated"] = page.evaluate("() => window.studio.latencies.slice()")
    out["engine"] = page.evaluate("() => window.studio.serverMs.slice()")  # server: the render
    out["server"] = page.evaluate("() => window.studio.totalMs.slice()")  # + load, encode
    # a mouse drag at 60 Hz
    page.evaluate("() => { window.studio.latencies = []; }")
    box = page.locator("#fixedpoint").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for i in range(edits):
        dx = 40 * (i / edits)
        page.mouse.move(x + dx, y + 0.3 * dx)
        time.sleep(0.016)
    page.mouse.up()
    page.wait_for_function(studio_check._SETTLED)
    out["drag"] = page.evaluate("() => window.studio.latencies.slice()")
    return out


def _p50_ms(work, n: int) -> float:
    times = []
    for i in range(n):
        t0 = time.perf_counter()
        work(i)
        times.append(1000 * (time.perf_counter() - t0))
    return statistics.median(times)


def _loader_case(name: str, runs: int, n: int, tmp: str) -> None:
    import yaml

    from motionfx.presets import resolve_preset
    from motionfx.presets.build import load_preset, preset_from_dict
    from motionfx.studio.document import StudioDocument

    found = resolve_preset(name)
    doc = StudioDocument.read(found.path)
    data = doc.plain()

    def edit(i: int) -> None:  # a new document each time (the loader's whole work)
        data["fps"] = 12 + (i % 20) / 4
        doc.update(data)

    def old(i: int) -> None:  # round one: libyaml's dump in a temporary file, PyYAML's composer
        edit(i)
        quick = yaml.dump(doc.plain(), Dumper=yaml.CSafeDumper, sort_keys=False, width=4096)
        with tempfile.TemporaryDirectory(dir=tmp) as folder:
            temp = Path(folder) / "studio-check.yaml"
            temp.write_text(quick, encoding="utf-8")
            load_preset(temp, check_sample=False)

    def new(i: int) -> None:  # the data to the loader, composed by libyaml
        edit(i)
        preset_from_dict(doc.plain(), path=found.path, check_sample=False)

    def text(i: int) -> None:  # the round-trip text to the loader (an error's lines; saving)
        edit(i)
        load_preset(found.path, text=doc.text(), check_sample=False)

    for run in range(runs):
        a, b, c = _p50_ms(old, n), _p50_ms(new, n), _p50_ms(text, n)
        print(
            f"  {name:10s} loader  run {run + 1}: temporary file {a:6.2f} ms, "
            f"data {b:6.2f} ms ({a / b:4.1f}x less), text {c:6.2f} ms"
        )


def bench_loader(runs: int, n: int) -> None:
    """The loader's part of an edit, and the pixels' conversion, old way against new."""
    import numpy as np

    print(f"  in process, {runs} runs x {n} loads (p50 per edit):")
    with tempfile.TemporaryDirectory(prefix="motionfx-bench-loader-") as tmp:
        for name in ("zoom-in", "both-eyes"):
            _loader_case(name, runs, n, tmp)
    frame = np.random.default_rng(0).integers(0, 256, (SIZE[1], SIZE[0], 3), dtype=np.uint8)
    for run in range(runs):
        a = _p50_ms(lambda i: cv2.cvtColor(frame, cv2.COLOR_BGR2RGBA).tobytes(), n)
        b = _p50_ms(lambda i: memoryview(cv2.cvtColor(frame, cv2.COLOR_BGR2RGBA)).cast("B"), n)
        print(f"  pixels {SIZE[0]}x{SIZE[1]}  run {run + 1}: copy {a:5.2f} ms, view {b:5.2f} ms")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--edits", type=int, default=40)
    parser.add_argument("--loader-only", action="store_true", help="only the in-process part")
    args = parser.parse_args(argv)
    print(f"bench_studio: load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    bench_loader(args.runs, args.edits)
    if args.loader_only:
        print(f"  load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
        return 0
    browser_path = check_playback.find_browser(None)
    if browser_path is None:
        print("bench_studio: no Chromium found (apt-get install chromium); skipped")
        return 0
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory(prefix="motionfx-bench-studio-") as tmp:
        image = Path(tmp) / "launch-640x360.png"
        source = cv2.imread(str(ROOT / "motionfx/data/samples/launch.png"))
        cv2.imwrite(str(image), cv2.resize(source, SIZE, interpolation=cv2.INTER_CUBIC))
        print(
            f"bench_studio: preview at {SIZE[0]}x{SIZE[1]}, {args.runs} runs x {args.edits} edits"
        )
        print(f"  load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=browser_path, args=studio_check.FLAGS)
            for preset, layer, key in CASES:
                proc, url = studio_check.start_studio(preset, Path(tmp) / "out", ["-i", str(image)])
                try:
                    page = browser.new_page(viewport={"width": 1600, "height": 1000})
                    page.set_default_timeout(120_000)
                    page.goto(url)
                    page.wait_for_function(studio_check._SETTLED)
                    for _ in range(3):  # warm: kernels loaded, masks and caches made
                        page.evaluate("() => edited()")
                        page.wait_for_function(studio_check._SETTLED)
                    for run in range(args.runs):
                        found = run_case(page, layer, key, args.edits)
                        for mode, values in found.items():
                            print(
                                f"  {preset:10s} {mode:8s} run {run + 1}: {len(values):3d} edits "
                                f"p50 {percentile(values, 50):6.1f} ms  "
                                f"p95 {percentile(values, 95):6.1f} ms  "
                                f"max {max(values):6.1f} ms  "
                                f"(mean {statistics.fmean(values):.1f})"
                            )
                    page.close()
                finally:
                    studio_check.stop(proc)
            browser.close()
        print(f"  load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
