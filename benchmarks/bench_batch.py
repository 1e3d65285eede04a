"""`make bench`, part 4: a batch of 16 photos at 1080p, serial against 2 local Dask workers.

Sixteen 1920×1080 textured PNGs (generated here, seeded) are rendered with an 8-frame zoom to
MP4 by :func:`motionfx.batch.batch_render`:

- **serial**: in this process, one item after another (``--workers 0``), with motionfx's
  default threads (one per core: the filter itself uses both cores);
- **serial, 1 thread**: the same with motionfx's threads set to 1 (what one worker has);
- **2 workers**: ``--workers 2``, a LocalCluster of two processes with one thread each,
  started fresh for the run (its start-up is timed apart, then the batch).

Each run does both, serial first, in the same process; three runs. Figures: the speed-up
(serial / 2 workers, the batch alone and with the cluster's start-up), the per-item time in a
worker, and the overhead: Dask's round trip per task (16 no-op tasks submitted and gathered on
the warm cluster) and the start-up (the cluster, then the first task on each worker, which
loads motionfx and its compiled kernels).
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

from motionfx.batch import batch_render
from motionfx.cluster import open_client

ITEMS = 16
SIZE = (1920, 1080)
RUNS = 3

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
    from motionfx.jit import warmup

    warmup()
    return time.perf_counter() - t0


def one_run(preset: Path, inputs: list[Path], out: Path) -> dict[str, float]:
    from motionfx.threads import set_threads

    set_threads(1)
    t0 = time.perf_counter()
    serial1 = batch_render(preset, inputs, out / "serial1", "mp4", force=True)
    t_serial1 = time.perf_counter() - t0
    assert serial1.count("rendered") == ITEMS, serial1
    set_threads(None)
    t0 = time.perf_counter()
    serial = batch_render(preset, inputs, out / "serial", "mp4", force=True)
    t_serial = time.perf_counter() - t0
    assert serial.count("rendered") == ITEMS, serial

    t0 = time.perf_counter()
    with open_client(workers=2) as client:
        t_start = time.perf_counter() - t0
        workers = list(client.scheduler_info()["workers"])
        loads = client.gather([client.submit(_load_motionfx, k, workers=[w], pure=False)
                               for k, w in enumerate(workers)])  # fmt: skip
        t_loaded = time.perf_counter() - t0
        t1 = time.perf_counter()
        dask = batch_render(preset, inputs, out / "dask", "mp4", client=client, force=True)
        t_dask = time.perf_counter() - t1
        assert dask.count("rendered") == ITEMS, dask
        t1 = time.perf_counter()
        client.gather([client.submit(_noop, k, pure=False) for k in range(ITEMS)])
        t_noop = time.perf_counter() - t1
    same = all(
        (out / "serial" / f"photo{k:02d}.mp4").read_bytes()
        == (out / "dask" / f"photo{k:02d}.mp4").read_bytes()
        for k in range(ITEMS)
    )
    return {
        "serial1": t_serial1,
        "speedup1": t_serial1 / t_dask,
        "serial": t_serial,
        "dask": t_dask,
        "start": t_start,
        "load": max(loads),
        "startup": t_loaded,
        "item_serial": statistics.median(i.seconds for i in serial.items),
        "item_worker": statistics.median(i.seconds for i in dask.items),
        "noop": t_noop / ITEMS,
        "speedup": t_serial / t_dask,
        "speedup_cold": t_serial / (t_dask + t_loaded),
        "identical": float(same),
    }


def main() -> None:
    print(f"bench_batch: {ITEMS} inputs at {SIZE[0]}x{SIZE[1]}, 8-frame zoom to .mp4, "
          f"{RUNS} runs; {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")  # fmt: skip
    from motionfx.jit import warmup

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
            print(
                f"run {run + 1}: serial {row['serial']:.2f} s (1 thread: {row['serial1']:.2f} s "
                f"-> speed-up {row['speedup1']:.2f}), 2 workers {row['dask']:.2f} s "
                f"(+ {row['start']:.2f} s cluster start, {row['load']:.2f} s kernel load) -> "
                f"speed-up {row['speedup']:.2f} ({row['speedup_cold']:.2f} with start-up); "
                f"per item {row['item_serial']:.3f} s serial, {row['item_worker']:.3f} s in a "
                f"worker; Dask round trip {row['noop'] * 1000:.1f} ms/task; outputs "
                f"{'byte-identical' if row['identical'] else 'DIFFERENT'}",
                flush=True,
            )
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    print(
        f"median of {RUNS}: speed-up {med['speedup']:.2f} (batch alone; over a 1-thread "
        f"serial run {med['speedup1']:.2f}), "
        f"{med['speedup_cold']:.2f} (with cluster start-up {med['startup']:.2f} s); "
        f"per item {med['item_worker']:.3f} s in a worker; overhead per item "
        f"{med['noop'] * 1000:.1f} ms (submit/gather) + start-up {med['startup']:.2f} s per "
        f"cluster"
    )
    if not all(r["identical"] for r in rows):
        sys.exit("bench_batch: the outputs of the two runs differ")


if __name__ == "__main__":
    main()
