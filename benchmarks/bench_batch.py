"""`make bench`, part 4: a batch of 16 photos at 1080p, serial against 2 local Dask workers.

Sixteen 1920×1080 textured PNGs (generated here, seeded) are rendered with an 8-frame zoom by
:func:`motionfx.workflows.batch.batch_render`, as PNG frames (an encoder without threads of its own)
and as H.264 ``.mp4`` (libx264 and the read-back decoder run their own threads):

- **serial**: in this process, one item after another (``--workers 0``), with motionfx's
  default threads (one per core);
- **2 workers**: ``--workers 2``, a LocalCluster of two processes with one thread each,
  started once per run (its start-up and the first task on each worker, which loads motionfx
  and its compiled kernels, are timed apart from the batches).

Each run does the serial batches, then the cluster's, in the same process; three runs. Figures:
the speed-up (serial / 2 workers, per format), the per-item time in a worker, Dask's round
trip per task (16 no-op tasks submitted and gathered on the warm cluster) and the start-up.
The outputs of the two ways are compared byte for byte.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from motionfx.rendering.cluster import open_client
from motionfx.workflows.batch import batch_render

ITEMS = 16
SIZE = (1920, 1080)
RUNS = 3
#: PNG frames (an encoder with no threads of its own) and H.264 (libx264 threads itself).
FORMATS = ("png", "mp4")

PRESET = """
name: bench-batch
description: 8-frame zoom for the batch benchmark
sample: {sample}
reference_size: [1920, 1080]
fps: 24
loop: none
frames:
  - tween: 6
  - x: {{u0: -24, x_U: 960}}
    y: {{v0: -14, y_V: 540}}
"""


def make_inputs(folder: Path) -> list[Path]:
    rng = np.random.default_rng(13)
    paths = []
    for k in range(ITEMS):
        noise = rng.random((SIZE[1] // 16, SIZE[0] // 16, 3)).astype(np.float32)
        img = cv2.resize(noise, SIZE, interpolation=cv2.INTER_CUBIC)
        path = folder / f"photo{k:02d}.png"
        cv2.imwrite(str(path), np.clip(img * 255, 0, 255).astype(np.uint8))
        paths.append(path)
    return paths


def _noop(x: int) -> int:
    return x


def _load_motionfx(_: int) -> float:
    """The first task a worker runs: import the renderer and load the compiled kernels."""
    t0 = time.perf_counter()
    from motionfx.engine.green import warmup

    warmup()
    return time.perf_counter() - t0


def one_run(preset: Path, inputs: list[Path], out: Path) -> dict[str, float]:
    """Per format: the serial batch, then the same on the 2-worker cluster (started once for
    the run: its start-up and the kernels' load timed apart)."""
    row: dict[str, float] = {}
    for fmt in FORMATS:
        t0 = time.perf_counter()
        serial = batch_render(preset, inputs, out / f"serial-{fmt}", fmt, force=True)
        row[f"serial_{fmt}"] = time.perf_counter() - t0
        assert serial.count("rendered") == ITEMS, serial
        row[f"item_serial_{fmt}"] = statistics.median(i.seconds for i in serial.items)
    t0 = time.perf_counter()
    with open_client(workers=2) as client:
        row["start"] = time.perf_counter() - t0
        workers = list(client.scheduler_info()["workers"])
        loads = client.gather([client.submit(_load_motionfx, k, workers=[w], pure=False)
                               for k, w in enumerate(workers)])  # fmt: skip
        row["load"] = max(loads)
        row["startup"] = time.perf_counter() - t0
        for fmt in FORMATS:
            t1 = time.perf_counter()
            dask = batch_render(preset, inputs, out / f"dask-{fmt}", fmt, client=client, force=True)
            row[f"dask_{fmt}"] = time.perf_counter() - t1
            assert dask.count("rendered") == ITEMS, dask
            row[f"item_worker_{fmt}"] = statistics.median(i.seconds for i in dask.items)
            row[f"speedup_{fmt}"] = row[f"serial_{fmt}"] / row[f"dask_{fmt}"]
        t1 = time.perf_counter()
        client.gather([client.submit(_noop, k, pure=False) for k in range(ITEMS)])
        row["noop"] = (time.perf_counter() - t1) / ITEMS
    row["identical"] = float(
        all(_tree(out / f"serial-{fmt}") == _tree(out / f"dask-{fmt}") for fmt in FORMATS)
    )
    return row


def _tree(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and ".motionfx-batch" not in p.parts
    }


def main() -> None:
    print(f"bench_batch: {ITEMS} inputs at {SIZE[0]}x{SIZE[1]}, 8-frame zoom to png and mp4, "
          f"{RUNS} runs; {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")  # fmt: skip
    from motionfx.engine.green import warmup

    warmup()  # the serial runs load the kernels here once, as a worker does at its first task
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        inputs = make_inputs(folder)
        preset = folder / "bench-batch.yaml"
        preset.write_text(PRESET.format(sample=inputs[0]))
        for run in range(RUNS):
            row = one_run(preset, inputs, folder / f"run{run}")
            rows.append(row)
            parts = [
                f"{fmt}: serial {row[f'serial_{fmt}']:.2f} s, 2 workers "
                f"{row[f'dask_{fmt}']:.2f} s -> speed-up {row[f'speedup_{fmt}']:.2f} (per item "
                f"{row[f'item_serial_{fmt}']:.3f} s serial, {row[f'item_worker_{fmt}']:.3f} s "
                "in a worker)"
                for fmt in FORMATS
            ]
            print(
                f"run {run + 1}: " + "; ".join(parts) + f"; cluster start {row['start']:.2f} s + "
                f"kernel load {row['load']:.2f} s; Dask round trip {row['noop'] * 1000:.1f} "
                f"ms/task; outputs {'byte-identical' if row['identical'] else 'DIFFERENT'}",
                flush=True,
            )
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    print(
        f"median of {RUNS}: speed-up "
        + ", ".join(f"{fmt} {med[f'speedup_{fmt}']:.2f}" for fmt in FORMATS)
        + " (the batch alone); per item in a worker "
        + ", ".join(f"{fmt} {med[f'item_worker_{fmt}']:.3f} s" for fmt in FORMATS)
        + f"; overhead {med['noop'] * 1000:.1f} ms per item (submit/gather) + start-up "
        f"{med['startup']:.2f} s per cluster (start {med['start']:.2f} s, kernels "
        f"{med['load']:.2f} s)"
    )
    if not all(r["identical"] for r in rows):
        sys.exit("bench_batch: the outputs of the two runs differ")


if __name__ == "__main__":
    main()
