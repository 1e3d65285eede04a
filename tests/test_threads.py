"""Issue 11 and issue 10 item 4: thread settings, the fused 8-bit store, cached tables, the
kernel cache. (Speed itself is in benchmarks/bench_green.py, never in a unit test.)"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time

import cv2
import numpy as np
import pytest

import motionfx
from motionfx import Flow1D, exact_warp, green_filter, threads
from motionfx.cli import main
from motionfx.engine.imaging import restore_dtype
from motionfx.errors import MotionfxError


@pytest.fixture
def restore_threads():
    before = threads.get_threads()
    yield
    threads.set_threads(before)


def test_set_threads_is_honoured(restore_threads):
    assert motionfx.set_threads(1) == 1 and threads.get_threads() == 1 and cv2.getNumThreads() == 1
    assert motionfx.set_threads(2) == 2 and threads.get_threads() == 2 and cv2.getNumThreads() == 2
    assert motionfx.set_threads(0) == threads.default_threads() >= 1  # 0: the default
    for bad in (-1, 1.5, "2", True):
        with pytest.raises(ValueError, match="whole number from 0 to 256"):
            motionfx.set_threads(bad)


def test_environment_variable(restore_threads, monkeypatch):
    monkeypatch.setenv("MOTIONFX_THREADS", " 1 ")
    assert threads.set_threads() == 1
    for bad in ("two", "-3", "1.5"):
        monkeypatch.setenv("MOTIONFX_THREADS", bad)
        with pytest.raises(
            MotionfxError, match=f"MOTIONFX_THREADS='{bad}': must be a whole number"
        ):
            threads.set_threads()
    monkeypatch.setenv("MOTIONFX_THREADS", "")
    assert threads.set_threads() == threads.default_threads()


def test_cli_threads_option_and_bad_environment(restore_threads, monkeypatch, capsys):
    assert main(["--threads", "1", "show", "zoom-in"]) == 0 and threads.get_threads() == 1
    capsys.readouterr()
    monkeypatch.setenv("MOTIONFX_THREADS", "lots")
    assert main(["show", "zoom-in"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "MOTIONFX_THREADS='lots'" in err
    assert main(["--threads", "2", "show", "zoom-in"]) == 0  # the option wins over the variable
    with pytest.raises(SystemExit) as exc:
        main(["--threads", "-1", "show", "zoom-in"])
    assert exc.value.code == 2


@pytest.mark.parametrize("count", [1, 2, 3])
def test_parallel_for_covers_every_task_once(restore_threads, count):
    threads.set_threads(count)
    seen, idents = [], set()

    def piece(lo, hi):
        idents.add(threading.get_ident())
        time.sleep(0.01)  # releases the GIL, as the nogil kernels do
        seen.extend(range(lo, hi))

    threads.parallel_for(piece, 37)
    assert sorted(seen) == list(range(37))
    assert len(idents) == 1 if count == 1 else 2 <= len(idents) <= count


def test_parallel_for_propagates_errors(restore_threads):
    threads.set_threads(2)

    def piece(lo, hi):
        time.sleep(0.005)
        if lo > 0:
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        threads.parallel_for(piece, 8)


X, Y = Flow1D.from_fixed_point(-3.0, 40.5), Flow1D.from_fixed_point(2.0, 20.0)
SHAPES = [(47, 83), (47, 83, 3), (47, 83, 4), (47, 83, 5), (30, 20, 3), (120, 700, 3)]


@pytest.mark.parametrize("shape", SHAPES)
def test_thread_counts_give_identical_results(restore_threads, shape):
    img = np.random.default_rng(3).random(shape).astype(np.float32) * 255
    threads.set_threads(1)
    one = green_filter(img, X, Y)
    threads.set_threads(3)
    assert np.array_equal(green_filter(img, X, Y), one)


FUSED_FLOWS = {  # fixed points between samples, on a sample (a copied position), none
    "x": ("x", 0.5, None),
    "x on a sample": ("x", 0.0, None),
    "y": (None, None, "uniform"),
    "y on a sample": (None, None, "on a sample"),
    "xy": ("x", 0.5, "uniform"),
    "xy on samples": ("x", 0.0, "on a sample"),
}


def _fused_flows(name, shape):
    has_x, frac, kind = FUSED_FLOWS[name]
    x = Flow1D.from_fixed_point(-6.0, shape[1] // 2 + frac) if has_x else None
    y = {None: None, "uniform": Flow1D(1.5), "on a sample": Flow1D.from_fixed_point(2.0, 20.0)}[
        kind
    ]
    return x, y


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("flows", FUSED_FLOWS)
def test_fused_integer_store_is_round_clip_of_the_float_path(dtype, shape, flows):
    """The last pass writes uint8/uint16 itself; it must equal rounding half to even and
    clipping the float32 result of the same image, bit for bit (strong flows overshoot, so
    the clipping is exercised at both ends)."""
    top = np.iinfo(dtype).max
    rows, cols = np.indices(shape[:2]) // 6  # a checkerboard of 6-pixel squares: it rings
    img = np.zeros(shape, dtype)
    img[(rows + cols) % 2 == 1] = top
    x, y = _fused_flows(flows, shape)
    got = green_filter(img, x, y)
    ref = green_filter(img.astype(np.float32), x, y)
    assert ref.min() < 0 and ref.max() > top  # the test does clip
    assert got.dtype == dtype and np.array_equal(got, np.clip(np.rint(ref), 0, top).astype(dtype))


def test_cached_tables_give_identical_results():
    from motionfx.engine import green

    img = np.random.default_rng(5).random((40, 90, 3)).astype(np.float32)
    green._tables.cache_clear()
    first = green_filter(img, X, Y)
    misses = green._tables.cache_info().misses
    again = green_filter(img, X, Y)
    assert green._tables.cache_info().misses == misses  # both axes' tables were reused
    green._tables.cache_clear()
    assert np.array_equal(first, again) and np.array_equal(green_filter(img, X, Y), first)
    tables = green._tables(90, X, np.dtype(np.float32))
    assert not any(t.flags.writeable for t in tables)  # shared: nobody may change them


def test_integer_restore_matches_numpy_rounding():
    rng = np.random.default_rng(6)
    for dtype in (np.uint8, np.uint16):
        top = np.iinfo(dtype).max
        vals = np.concatenate(
            [
                rng.random(997) * (top + 40) - 20,
                np.arange(-3, 6) + 0.5,
                [top - 0.5, top + 0.5, np.inf, -np.inf, -0.0],
            ]
        )
        for src in (vals.astype(np.float32).reshape(1, -1, 1), vals.reshape(-1, 1)):
            want = np.clip(np.rint(src), 0, top).astype(dtype)
            assert np.array_equal(restore_dtype(src, dtype), want)
        with pytest.raises(ValueError, match="NaN"):
            restore_dtype(np.array([[1.0, np.nan]], np.float32), dtype)


def test_uint8_warp_within_its_stated_rounding():
    """warpAffine's own 8-bit path: within 0.53 of the float64 exact warp (0.524 measured)."""
    img = np.random.default_rng(7).integers(0, 256, (60, 90), dtype=np.uint8)
    x, y = Flow1D.from_fixed_point(-3.3, 40.5), Flow1D.from_fixed_point(2.2, 30.0)
    got = exact_warp(img, x, y)
    ref = exact_warp(img.astype(np.float64), x, y)
    assert got.dtype == np.uint8
    assert np.max(np.abs(got - ref)) <= 0.53
    assert np.mean(got == np.rint(ref)) > 0.98  # mostly the nearest integer


def test_cold_cache_compiles_once_with_one_notice(tmp_path):
    """A cold cache (here a fresh NUMBA_CACHE_DIR, which motionfx respects) compiles with a
    one-line notice on the CLI's stderr (-q hides it); the next process loads from it
    silently."""
    cache = tmp_path / "cache"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    cmd = [
        sys.executable,
        "-m",
        "motionfx",
        "render",
        "zoom-in",
        "--size",
        "8x8",
        "--frame",
        "3",
        "-o",
        str(tmp_path / "f.png"),
    ]
    cold = subprocess.run(cmd, env=env, capture_output=True, text=True)
    assert cold.returncode == 0, cold.stderr
    assert cold.stderr.count("motionfx: compiling the filter kernels") == 1
    assert any(cache.rglob("*.nbi"))  # the index files went to the cache folder
    warm = subprocess.run(cmd, env=env, capture_output=True, text=True)
    assert warm.returncode == 0 and "compiling" not in warm.stderr


def test_warmup_leaves_nothing_to_compile():
    from motionfx.engine import green

    motionfx.warmup()
    info = motionfx.warmup()
    # three sweeps (the two of a constant flow and the per-line sweep), each compiled for
    # every dtype pair, the exact warp's kernel for each of the four image dtypes, and the
    # feather's distance transform
    assert info["compiled"] == 0 and info["signatures"] == 3 * len(green.KERNEL_DTYPES) + 5


def test_kernel_cache_folder_and_numba_config_left_alone():
    """The kernels cache in motionfx's folder; other numba code keeps numba's own setting."""
    from pathlib import Path

    import numba

    from motionfx.engine import green, jit

    for kernel in (green._sweep_inner, green._sweep_outer, green._sweep_lines):
        assert Path(kernel._cache._cache_path).is_relative_to(jit.cache_dir())
    assert numba.config.CACHE_DIR == os.environ.get("NUMBA_CACHE_DIR", "")


def test_the_compile_notice_marker_is_once_per_install(tmp_path, monkeypatch):
    from motionfx.engine import jit

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    marker = jit.notice_marker()
    assert marker.parent == tmp_path / "cache" and not marker.exists()
    assert jit._first_notice() is True  # the first process of this install says it
    assert marker.exists()
    assert jit._first_notice() is False  # a later one does not
    blocked = tmp_path / "file"
    blocked.write_text("")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(blocked / "cache"))  # a cache that cannot be made
    assert jit._first_notice() is True and jit._first_notice() is True
