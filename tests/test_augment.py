"""motionfx.workflows.augment: GreenMotion inside albumentations pipelines, against green_filter called
directly with flows built here from the parameters albumentations drew."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from motionfx import Flow1D, green_filter
from motionfx.workflows.augment import green_motion, motion_flows

try:  # (motionfx.workflows.augment, imported above, keeps albumentations' import off the network)
    import albumentations as A

    from motionfx.workflows.augment import GreenMotion
except ImportError:
    A = GreenMotion = None

needs_albumentations = pytest.mark.skipif(
    A is None, reason="albumentations is not installed (the augment extra; make venv installs it)"
)


def image(dtype, shape=(48, 64, 3), seed=0):
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, shape).astype(np.uint8)
    return img.astype(np.float32) / 255.0 if dtype == np.float32 else img


def flows_from(params, shape):
    """The flows of the drawn parameters, from the definitions (not motion_flows): U(x) =
    s (x - cx) + dx across; V(y) = s (y - yc) - dy in the y-up frame, yc = H - 1 - cy."""
    h, w = shape[:2]
    s, (dx, dy) = params["slope"], params["shift"]
    cx, cy = params["centre"] if params["centre"] is not None else ((w - 1) / 2, (h - 1) / 2)
    yc = h - 1 - cy
    return Flow1D(dx - s * cx, s), Flow1D(-dy - s * yc, s)


@needs_albumentations
@pytest.mark.parametrize("dtype", [np.uint8, np.float32])
def test_green_motion_in_a_compose_pipeline_is_the_green_filter_of_the_drawn_motion(dtype):
    motion = GreenMotion(
        zoom=(-0.08, 0.08), translate=((-4, 4), (-4, 4)), centre=((0.2, 0.8), (0.2, 0.8)), p=1.0
    )
    pipeline = A.Compose([A.HorizontalFlip(p=1.0), motion], seed=11)
    img = image(dtype)
    out = pipeline(image=img)["image"]
    params = motion.get_applied_params()
    assert out.shape == img.shape and out.dtype == img.dtype
    assert -0.08 <= params["slope"] <= 0.08 and params["slope"] != 0.0
    assert all(-4 <= d <= 4 for d in params["shift"])
    x, y = flows_from(params, img.shape)
    expected = green_filter(img[:, ::-1], x, y)  # after the flip, the motion
    assert np.array_equal(out, expected)
    assert np.abs(out.astype(np.float64) - img[:, ::-1]).mean() > 0.01 * (
        255 if dtype == np.uint8 else 1
    )


@needs_albumentations
def test_seeded_pipelines_repeat_and_seeds_differ():
    def run(seed):
        motion = GreenMotion(zoom=0.05, translate=((-3, 3), (-3, 3)), p=1.0)
        out = A.Compose([A.RandomBrightnessContrast(p=1.0), motion], seed=seed)(
            image=image(np.uint8)
        )["image"]
        return out, motion.get_applied_params()["slope"]

    (a, sa), (b, sb), (c, sc) = run(5), run(5), run(6)
    assert np.array_equal(a, b) and sa == sb
    assert sa != sc and not np.array_equal(a, c)


def test_a_translation_moves_content_the_way_it_says():
    """A bright column: translated right (dx > 0) its energy trails to the right of it;
    translated down (dy > 0), a bright row's trails below it."""
    img = np.zeros((41, 41), np.float32)
    img[:, 20] = 1.0
    right = green_motion(img, 0.0, shift=(3.0, 0.0))
    cols = np.arange(41)
    assert (right.sum(axis=0) * cols).sum() / right.sum() > 21.0
    img = np.zeros((41, 41), np.float32)
    img[20, :] = 1.0
    down = green_motion(img, 0.0, shift=(0.0, 3.0))
    assert (down.sum(axis=1) * cols).sum() / down.sum() > 21.0
    # A zoom leaves its fixed point's pixel where it is and spreads the rest outwards.
    x, y = motion_flows((41, 41), 0.05, centre=(10.0, 30.0))
    assert x(10.0) == 0.0 and y(41 - 1 - 30.0) == 0.0


@needs_albumentations
def test_gray_and_single_channel_keep_their_shape():
    motion = GreenMotion(zoom=0.05, p=1.0)
    for shape in [(32, 40), (32, 40, 1)]:
        img = image(np.uint8, shape)
        out = A.Compose([motion], seed=1)(image=img)["image"]
        assert out.shape == img.shape and out.dtype == np.uint8


@needs_albumentations
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(zoom=(0.1, -0.1)), "low <= high"),
        (dict(zoom=(-0.9, 0.1)), "u1's range"),
        (dict(zoom="big"), "zoom must be"),
        (dict(translate=(1, 2, 3)), "translate must be"),
        (dict(centre=((0.4, 0.6),)), "centre must be"),
    ],
)
def test_bad_ranges_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GreenMotion(**kwargs)


def test_the_module_imports_without_albumentations():
    """albumentations blocked: motionfx.workflows.augment imports, green_motion works, and GreenMotion
    is an ImportError naming the extra."""
    code = (
        "import sys; sys.modules['albumentations'] = None\n"
        "import numpy as np, motionfx.workflows.augment as m\n"
        "print(m.green_motion(np.zeros((4, 4), np.uint8), 0.0, (1.0, 0.0)).shape)\n"
        "try:\n    from motionfx.workflows.augment import GreenMotion\n"
        "except ImportError as e:\n    print('ImportError:', e)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == [
        "(4, 4)",
        "ImportError: motionfx.workflows.augment.GreenMotion needs albumentations: "
        "pip install 'motionfx[augment]'",
    ]
