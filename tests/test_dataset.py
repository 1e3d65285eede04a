"""motionfx dataset (issue 13): synthesised frames, ground-truth flow (.flo), a manifest.

The flow is checked against references that do not share its code: warping the input with the
written flow through ``cv2.remap`` gives motionfx's exact warp (``method: exact``, which goes
through ``cv2.warpAffine`` and :func:`motionfx.engine.warp.warp_matrix`), and two optical-flow
estimators of OpenCV (DIS, Farneback) on (synthesised frame, input) agree with it on textured
pixels. Files are read with OpenCV's own .flo reader.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from motionfx import Flow1D, exact_warp, resolve_preset
from motionfx.cli import main
from motionfx.presets import FrameFlow, region_mask
from motionfx.workflows.batch import STAMP_DIR
from motionfx.workflows.dataset import MANIFEST, flo_bytes, flow_field, make_dataset, read_flo

from .test_batch import client, dask_processes, run_cli, small_preset, textured  # noqa: F401

#: Zoom about an interior point on both axes, a translation with a vertical zoom, and a
#: horizontal translation nearly uniform (fixed point far outside): up to 12 px of motion.
FRAMES = (
    "  - {}\n"
    "  - {x: {u0: -3, x_U: 60}, y: {v0: 2, y_V: 50}}\n"
    "  - {x: {u0: 2.5, u1: 0}, y: {v0: -1.5, v2: 0.01}}\n"
    "  - {x: {u0: 4, x_U: 200}}\n"
)


@pytest.fixture
def exact_dataset(tmp_path):
    preset = small_preset(tmp_path, "flow-exact", "exact", FRAMES)
    image = textured(tmp_path / "tex.png", 5, (192, 160))
    out = tmp_path / "ds"
    summary = make_dataset([preset], [image], out)
    assert summary.count("rendered") == 1
    records = [json.loads(line) for line in (out / MANIFEST).read_text().splitlines()]
    return image, out, records


def grid(flow: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    h, w = flow.shape[:2]
    gx, gy = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    return gx + flow[..., 0], gy + flow[..., 1]


def test_remap_with_the_written_flow_is_the_exact_warp(exact_dataset):
    image, out, records = exact_dataset
    src = cv2.imread(str(image))
    assert len(records) == 4
    for record in records:
        flow = cv2.readOpticalFlow(str(out / record["flow"]))  # OpenCV's own .flo reader
        assert flow.shape == (160, 192, 2) and flow.dtype == np.float32
        assert np.array_equal(flow, read_flo(out / record["flow"]))
        frame = cv2.imread(str(out / record["image"]))
        warped = cv2.remap(src, *grid(flow), cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        # remap samples at 1/32 pixel, warpAffine in fixed point: measured at most 1 level
        assert np.abs(warped.astype(int) - frame.astype(int)).max() <= 1, record["frame"]
        # the manifest's parameters are the ones that made the frame
        p = record["parameters"]
        direct = exact_warp(src, Flow1D(p["u0"], p["u1"]), Flow1D(p["v0"], p["v2"]))
        assert np.array_equal(direct, frame)


def test_an_independent_estimator_finds_the_written_flow(exact_dataset):
    image, out, records = exact_dataset
    src = cv2.cvtColor(cv2.imread(str(image)), cv2.COLOR_BGR2GRAY)
    grad = np.hypot(cv2.Sobel(src, cv2.CV_32F, 1, 0), cv2.Sobel(src, cv2.CV_32F, 0, 1))
    m = 16  # borders: replicated pixels have no motion to find
    textured_px = np.zeros(src.shape, bool)
    textured_px[m:-m, m:-m] = True
    textured_px &= grad > np.percentile(grad, 20)
    dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
    for record in records[1:]:
        truth = cv2.readOpticalFlow(str(out / record["flow"]))
        assert np.abs(truth).max() > 2.0  # there is motion to find
        frame = cv2.cvtColor(cv2.imread(str(out / record["image"])), cv2.COLOR_BGR2GRAY)
        # from the synthesised frame to the input: the direction the .flo is written in
        for estimate, median, p95 in (
            (dis.calc(frame, src, None), 0.1, 0.25),  # measured <= 0.05 and <= 0.11
            (
                cv2.calcOpticalFlowFarneback(frame, src, None, 0.5, 3, 15, 3, 5, 1.2, 0),
                0.15,
                0.3,  # measured <= 0.073 and <= 0.15
            ),
        ):
            err = np.linalg.norm(estimate - truth, axis=2)[textured_px]
            assert np.median(err) < median and np.percentile(err, 95) < p95, record["frame"]
        # the reverse direction (or a flipped dy) is far off: the test can fail
        wrong = truth.copy()
        wrong[..., 1] *= -1
        if np.abs(truth[..., 1]).max() > 1:
            err = np.linalg.norm(dis.calc(frame, src, None) - wrong, axis=2)[textured_px]
            assert np.median(err) > 1.0


def test_flow_convention_signs_and_units():
    # x right, y down, backward (output -> input): uniform u0 = 2 (content moves right by 2)
    # comes from 2 px to the left; v0 = 1 in the paper's y-up frame (content moves up) comes
    # from 1 row below (dy = +1)
    flow = flow_field(FrameFlow(Flow1D(2.0), Flow1D(1.0), 0), (5, 4))
    assert np.all(flow[..., 0] == -2.0) and np.all(flow[..., 1] == 1.0)
    # a zoom about x_U = 2: the fixed point does not move, the rest comes from nearer it
    zoom = flow_field(FrameFlow(Flow1D.from_fixed_point(-0.5, 2.0), None, 0), (5, 1))[0, :, 0]
    assert zoom[2] == 0.0 and zoom[0] > 0 > zoom[4]
    assert not np.any(flow_field(FrameFlow(None, None, 0), (3, 2)))
    data = flo_bytes(flow)
    assert data[:4] == b"PIEH" and len(data) == 12 + 8 * 5 * 4


def test_manifest_records_every_frame_with_its_parameters(tmp_path):
    inputs = [textured(tmp_path / "in" / f"a{k}.png", k) for k in range(2)]
    presets = [small_preset(tmp_path, "p-one"), resolve_preset("zoom-in").path]
    out = tmp_path / "ds"
    summary = make_dataset(presets, inputs, out, method="exact")
    assert summary.count("rendered") == 4
    records = [json.loads(line) for line in (out / MANIFEST).read_text().splitlines()]
    zoom_frames = len(resolve_preset("zoom-in").schedule())
    assert len(records) == 2 * (3 + zoom_frames)
    assert [(Path(r["input"]).name, r["preset"]) for r in records[:4]] == [
        ("a0.png", "p-one"),
        ("a0.png", "p-one"),
        ("a0.png", "p-one"),
        ("a0.png", "zoom-in"),
    ]
    zoom = [r for r in records if r["preset"] == "zoom-in" and r["input"].endswith("a1.png")]
    schedule = resolve_preset("zoom-in").schedule((64, 48))
    for record, frame in zip(zoom, schedule, strict=True):
        assert record["size"] == [64, 48] and record["method"] == "exact"
        assert record["parameters"]["u0"] == (frame.x.u0 if frame.x else 0.0)
        assert record["parameters"]["x_U"] == (frame.x.fixed_point if frame.x else None)
        assert record["parameters"]["v2"] == (frame.y.u1 if frame.y else 0.0)
        assert (out / record["image"]).is_file() and (out / record["flow"]).is_file()
        assert record["image"] == f"a1/zoom-in/{record['frame']:04d}.png"


def test_cluster_run_equals_serial_and_reruns_skip(client, tmp_path):  # noqa: F811
    inputs = [textured(tmp_path / "in" / f"a{k}.png", k) for k in range(3)]
    preset = small_preset(tmp_path)
    make_dataset([preset], inputs, tmp_path / "serial")
    summary = make_dataset([preset], inputs, tmp_path / "dask", client=client)
    assert summary.count("rendered") == 3

    def files(root: Path) -> dict[str, bytes]:
        return {
            str(p.relative_to(root)): p.read_bytes()
            for p in sorted(root.rglob("*"))
            if p.is_file() and STAMP_DIR not in p.parts
        }

    assert files(tmp_path / "dask") == files(tmp_path / "serial")
    manifest = (tmp_path / "dask" / MANIFEST).read_bytes()
    again = make_dataset([preset], inputs, tmp_path / "dask", client=client)
    assert again.count("skipped") == 3
    assert (tmp_path / "dask" / MANIFEST).read_bytes() == manifest  # rebuilt from the stamps
    forced = make_dataset([preset], inputs, tmp_path / "dask", client=client, force=True)
    assert forced.count("rendered") == 3
    # a shorter schedule: the frames past its end go, as they leave the manifest
    preset.write_text(preset.read_text().rsplit("  - {x: {u0: -2", 1)[0])
    make_dataset([preset], inputs, tmp_path / "dask", client=client)
    assert sorted(p.name for p in (tmp_path / "dask" / "a0" / "tiny-zoom").iterdir()) == [
        "0000.flo", "0000.png", "0001.flo", "0001.png"
    ]  # fmt: skip
    assert len((tmp_path / "dask" / MANIFEST).read_text().splitlines()) == 3 * 2


def test_cli_dataset_on_a_separate_scheduler(tmp_path):
    for k in range(2):
        textured(tmp_path / "in" / f"a{k}.png", k)
    preset = small_preset(tmp_path)
    with dask_processes(tmp_path) as address:
        done = run_cli(
            "dataset", str(preset), "-i", str(tmp_path / "in"), "-o", str(tmp_path / "ds"),
            "--scheduler", address, "--json",
        )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["rendered"] == 2
    assert len((tmp_path / "ds" / MANIFEST).read_text().splitlines()) == 2 * 3


def test_cli_dataset_bad_items_and_videos(tmp_path, capsys):
    good = textured(tmp_path / "in" / "good.png", 1)
    bad = tmp_path / "in" / "bad.png"
    bad.write_bytes(b"junk")
    video = tmp_path / "in" / "clip.mp4"
    video.write_bytes(b"junk")
    preset = small_preset(tmp_path)
    argv = ["dataset", str(preset), "-i", str(tmp_path / "in"), "-o", str(tmp_path / "ds")]
    assert main([*argv, "--workers", "0"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert [line for line in err if "bad.png:" in line] == [
        f"motionfx: error: {bad}: not an image format OpenCV can read "
        "(PNG, JPEG, TIFF, WebP, BMP, GIF, PNM, ...)"
    ]
    assert [line for line in err if "clip.mp4:" in line] == [
        f"motionfx: error: {video}: a dataset is made from still images, not videos"
    ]
    records = (tmp_path / "ds" / MANIFEST).read_text().splitlines()
    assert len(records) == 3 and all(str(good) in line for line in records)


def test_layers_and_regions_give_each_region_its_flow(tmp_path):
    """Two layers in feathered rects: inside each, its own flow (the remap check holds there);
    outside both, zero flow and the input itself; in the feathers, Middlebury's unknown."""
    frames = (
        "layers:\n"
        "  - name: left\n"
        "    region: {rect: [8, 8, 60, 50], feather: 4}\n"
        "    frames:\n"
        "      - {}\n"
        "      - {x: {u0: -3, x_U: 38}, y: {v0: 2, y_V: 33}}\n"
        "  - name: right\n"
        "    region: {rect: [110, 60, 60, 80], feather: 3}\n"
        "    frames:\n"
        "      - {}\n"
        "      - {x: {u0: 2.5, u1: 0}}\n"
    )
    preset = small_preset(tmp_path, "two-rects", "exact", "  - {}\n")
    text = preset.read_text().replace("reference_size: [64, 48]", "reference_size: [192, 160]")
    preset.write_text(text.split("frames:\n")[0] + frames)
    image = textured(tmp_path / "tex.png", 7, (192, 160))
    out = tmp_path / "ds"
    assert make_dataset([preset], [image], out).count("rendered") == 1
    records = [json.loads(line) for line in (out / MANIFEST).read_text().splitlines()]
    assert [r["frame"] for r in records] == [0, 1]
    assert [layer["name"] for layer in records[1]["layers"]] == ["left", "right"]
    src = cv2.imread(str(image))
    loaded = resolve_preset(str(preset))
    masks = [
        region_mask(layer.region, (192, 160), loaded.reference_size) for layer in loaded.layers
    ]
    inside = [m >= 1.0 for m in masks]
    feather = (masks[0] > 0) & (masks[0] < 1) | (masks[1] > 0) & (masks[1] < 1)
    outside = (masks[0] == 0) & (masks[1] == 0)
    assert inside[0].sum() > 2000 and inside[1].sum() > 3000 and feather.sum() > 500
    flow = cv2.readOpticalFlow(str(out / records[1]["flow"]))
    frame = cv2.imread(str(out / records[1]["image"]))
    assert (flow[outside] == 0).all() and np.array_equal(frame[outside], src[outside])
    assert (flow[feather] > 1e9).all()  # unknown, as Middlebury's readers test it
    for k, layer in enumerate(records[1]["layers"]):
        p = layer["parameters"]
        own = flow_field(
            FrameFlow(Flow1D(p["u0"], p["u1"]), Flow1D(p["v0"], p["v2"]), 1), (192, 160)
        )
        assert np.array_equal(flow[inside[k]], own[inside[k]])
        warped = cv2.remap(src, *grid(own), cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        # as in the whole-frame test: remap against warpAffine, at most 1 level
        assert np.abs(warped[inside[k]].astype(int) - frame[inside[k]].astype(int)).max() <= 1
