"""Reproduce the paper's figures and tables: writes docs/paper.md and docs/paper/*.png.

Run with ``make figures`` (needs the ``docs`` extra, matplotlib). Everything is computed
through motionfx's public API; the image figures are rendered from the bundled presets,
found by name (``motionfx.presets.resolve_preset``). The output is deterministic: the
plots use the Agg backend, fixed fonts and sizes, and no PNG metadata that would change
between runs, so running it twice gives byte-identical files.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import cv2  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import motionfx  # noqa: E402
from motionfx import Flow1D, exact_warp, green_filter, green_filter_1d  # noqa: E402
from motionfx.analysis.estimate import PAPER_TABLES, paper_estimate  # noqa: E402
from motionfx.analysis.validation import CASES, case_estimates, given_parameters  # noqa: E402
from motionfx.engine.baselines import apply_method  # noqa: E402
from motionfx.presets import PRESETS_DIR, load_preset, resolve_preset  # noqa: E402
from motionfx.rendering.compare import compare_grid, still_figure  # noqa: E402

DOCS = Path(__file__).resolve().parent
OUT = DOCS / "paper"
LOWER = 2 - 2 * math.sqrt(2)

plt.rcParams.update(
    {
        "figure.dpi": 100,
        "savefig.dpi": 100,
        "font.family": "DejaVu Sans",
        "font.size": 9,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "svg.hashsalt": "motionfx",
        "path.simplify": False,
    }
)


def save_plot(fig, name: str) -> str:
    fig.tight_layout()
    fig.savefig(OUT / name, metadata={"Software": None})
    plt.close(fig)
    return f"paper/{name}"


def save_image(image: np.ndarray, name: str) -> str:
    # cv2's PNG writer stores no time or software tag: the bytes depend on the pixels only
    if not cv2.imwrite(str(OUT / name), image):
        raise OSError(f"could not write {OUT / name}")
    return f"paper/{name}"


# --------------------------------------------------------------------------------------------
# The kernels in closed form (eq. 12 and its mirror; eq. 4)


def roots(u1: float) -> tuple[float, float]:
    """α = 1/2 − 1/u1 and β = √(1 + u1 − u1²/4)/|u1| (eq. 13)."""
    return 0.5 - 1.0 / u1, math.sqrt(1.0 + u1 - 0.25 * u1 * u1) / abs(u1)


def kernel(x: np.ndarray, xi: float | np.ndarray, u0: float, u1: float) -> np.ndarray:
    """G(x, ξ): eq. (12) for x > x_U and its mirror image for x < x_U, 0 upstream-wrong side.

    With Δ = ln|x − x_U| − ln|ξ − x_U| taken downstream (Δ ≥ 0 away from x_U for an expansion,
    towards it for a contraction), G = 2/(u1²β|ξ − x_U|)·e^(−|α|Δ)·sin(βΔ).
    """
    x_u = -u0 / u1
    alpha, beta = roots(u1)
    x, xi = np.broadcast_arrays(np.asarray(x, float), np.asarray(xi, float))
    same_side = np.sign(x - x_u) == np.sign(xi - x_u)
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.log(np.abs(x - x_u) / np.abs(xi - x_u)) * (1 if u1 > 0 else -1)
        g = (
            2.0
            / (u1 * u1 * beta * np.abs(xi - x_u))
            * np.exp(-abs(alpha) * delta)
            * np.sin(beta * delta)
        )
    return np.where(same_side & (delta > 0), g, 0.0)


def sampled_flow(u0: float, u1: float, x0: float, h: float) -> Flow1D:
    """The flow U(x) = u0 + u1·x on the grid x = x0 + h·i, in sample units."""
    return Flow1D((u0 + u1 * x0) / h, u1)


def operator_rows(u0: float, u1: float, x: np.ndarray) -> np.ndarray:
    """motionfx's operator as a matrix on the grid ``x``: A[i, j] = weight of f1(x_j) in f2(x_i),
    divided by the step (a density in ξ, comparable with G)."""
    h = x[1] - x[0]
    a = green_filter_1d(np.eye(len(x)), sampled_flow(u0, u1, x[0], h), axis=0)
    return a / h


# --------------------------------------------------------------------------------------------
# Figures 2-5: the 1D operator


def fig2() -> tuple[str, str]:
    u0, u1 = 2 / 3, -1 / 3
    x = np.linspace(0.5, 4.0, 3501)
    f1 = np.sin(x * x) / x
    s = (x - u0) / (1 + u1)
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    ax.plot(x[::40], f1[::40], "o", mfc="none", ms=4, label="f1(x) = sin(x²)/x")
    ax.plot(x, np.sin(s * s) / s, "-", label="M_U[f1](x), eq. (8)")
    ax.axvline(-u0 / u1, color="gray", lw=0.8, ls="--")
    ax.set_xlabel("x")
    ax.set_title("Fig. 2: (u0, u1) = (2/3, −1/3), x_U = 2")
    ax.legend(loc="upper right")
    return save_plot(fig, "fig2.png"), ""


def fig3() -> tuple[str, str]:
    u0, u1, xi = 0.1, 0.002, 0.0
    h = 1e-3
    x = np.arange(-0.1, 1.2 + h / 2, h)
    rows = operator_rows(u0, u1, x)
    j = int(round((xi - x[0]) / h))
    response = rows[:, j]  # f2 for f1 a unit-area hat at ξ = 0: G(x, 0) up to the hat's width
    closed = kernel(x, xi, u0, u1)
    right = x > 0.02
    err = np.max(np.abs(response - closed)[right]) / np.max(np.abs(closed))
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    ax.plot(x, closed, "-", label="G+(x, 0), eq. (12)")
    ax.plot(x[::25], response[::25], "x", ms=4, label="motionfx: response to a hat at ξ = 0")
    ax.set_xlabel("x")
    ax.set_title("Fig. 3: G+ for ξ = 0, u0 = 0.1, u1 = 0.002 (x_U = −50)")
    ax.legend()
    peak = x[np.argmax(closed)]
    first = np.mean(x * closed) / np.mean(closed)
    note = (
        f"Largest gap between the closed form and motionfx's impulse response beyond "
        f"x = 0.02: {err:.1e} of the peak (the hat's own width, 0.001). Peak at "
        f"x = {peak:.3f}; first moment ∫xG/∫G = {first:.4f} (U(0) = 0.1)."
    )
    return save_plot(fig, "fig3.png"), note


def fig4() -> tuple[str, str]:
    h = 0.02
    xi = np.arange(-14.0, 18.0 + h / 2, h)
    fig, axes = plt.subplots(3, 2, figsize=(8.0, 6.0))
    worst = 0.0
    for col, (title, u0, u1, xs) in enumerate(
        (
            ("a: expansion, u0 = 1, u1 = 0.25 (x_U = −4)", 1.0, 0.25, (2.0, -10.0)),
            ("b: contraction, u0 = 1, u1 = −0.25 (x_U = 4)", 1.0, -0.25, (10.0, -2.0)),
        )
    ):
        x_u = -u0 / u1
        rows = operator_rows(u0, u1, xi)
        top = axes[0, col]
        top.plot(xi, u0 + u1 * xi, "-", label="U(x)")
        top.axhline(0, color="k", lw=0.6)
        top.axvline(x_u, color="gray", ls="--", lw=0.8)
        for x in xs:
            top.plot([x], [u0 + u1 * x], "o")
        top.set_title(title)
        top.legend(loc="upper left")
        for row, x in zip((1, 2), xs):
            i = int(round((x - xi[0]) / h))
            closed = kernel(np.full_like(xi, x), xi, u0, u1)
            ax = axes[row, col]
            ax.plot(xi, closed, "-", label=f"G(x = {x:g}, ξ) closed form")
            # the end samples also carry the weight of the replicated border: left out
            ax.plot(xi[10:-1:10], rows[i, 10:-1:10], "x", ms=3, label="motionfx (operator row)")
            ax.axvline(x_u, color="gray", ls="--", lw=0.8)
            ax.axvline(x, color="C1", lw=0.8)
            side = "+" if (xi < x)[np.argmax(np.abs(closed))] else "−"
            ax.set_ylabel(f"G{side}(x, ξ)")
            ax.legend(loc="upper right", fontsize=7)
            inner = np.abs(xi - x) > 3 * h
            inner[[0, -1]] = False
            worst = max(worst, np.max(np.abs(rows[i] - closed)[inner]) / np.max(np.abs(closed)))
        axes[2, col].set_xlabel("ξ")
    note = (
        f"Lines: the closed form; crosses: a row of motionfx's operator (grid step {h}). "
        f"Largest gap away from ξ = x and the two end samples (which also carry the weight of "
        f"the replicated border): {worst:.1e} of the peak."
    )
    return save_plot(fig, "fig4.png"), note


def fig5() -> tuple[str, str]:
    step, x0 = 1e-3, 0.5
    x = x0 + step * np.arange(3501)
    f1 = np.sin(x * x) / x
    u0, u1 = 2 / 3, -1 / 3
    f2 = green_filter_1d(f1, sampled_flow(u0, u1, x0, step))
    s = (x - u0) / (1 + u1)
    matched = np.sin(s * s) / s
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    ax.plot(x[::40], f1[::40], "o", mfc="none", ms=4, label="f1(x)")
    ax.plot(x, matched, "-", label="M_U[f1](x)")
    ax.plot(x[20::40], f2[20::40], "x", ms=4, label="f1 * G (motionfx)")
    ax.axvline(2.0, color="gray", ls="--", lw=0.8)
    ax.set_xlabel("x")
    ax.set_title("Fig. 5: (u0, u1) = (2/3, −1/3), x_U = 2")
    ax.legend(loc="upper right")
    parts = []
    for half in (0.1, 0.3, 1.0):
        near = np.abs(x - 2.0) < half
        parts.append(
            f"|x − 2| < {half:g}: {np.max(np.abs(f2 - matched)[near]):.3f} "
            f"(f1 itself: {np.max(np.abs(f1 - matched)[near]):.3f})"
        )
    note = "Largest |f1 * G − M_U[f1]|: " + "; ".join(parts) + "."
    return save_plot(fig, "fig5.png"), note


# --------------------------------------------------------------------------------------------
# Ringing


def overshoot_theory(u1: float) -> float:
    if u1 == 0:
        return math.exp(-math.pi)
    alpha, beta = roots(u1)
    return math.exp(-abs(alpha) * math.pi / beta)


def step_overshoot(u1: float, distance: float = 200.0, n: int = 60000) -> float:
    """Overshoot of a unit step ``distance`` px from the fixed point (downstream side)."""
    x = np.arange(n, dtype=float)
    if u1 > 0:
        flow, f1 = Flow1D.from_fixed_point(0.5 * u1, -0.5), (x >= distance).astype(float)
    elif u1 < 0:
        flow, f1 = Flow1D(-u1 * (n - 0.5), u1), (x <= n - 0.5 - distance).astype(float)
    else:
        flow, f1 = Flow1D(10.0), (x >= n // 2).astype(float)
    f2 = green_filter_1d(f1, flow)
    return max(f2.max() - 1.0, -f2.min())


def threshold_u1(level: float) -> float:
    """The u1 > 0 where the theoretical overshoot reaches ``level`` (bisection)."""
    lo, hi = 1e-6, 2.0 - 1e-9
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if overshoot_theory(mid) < level else (lo, mid)
    return 0.5 * (lo + hi)


def fig_overshoot() -> tuple[str, str, dict]:
    u = np.linspace(LOWER + 1e-3, 2.0 - 1e-3, 800)
    theory = [overshoot_theory(v) for v in u]
    pts = [
        -0.8,
        -0.6,
        -0.4,
        -0.2,
        -0.05,
        0.0,
        0.05,
        0.1,
        0.2,
        0.286,
        0.4,
        0.6,
        0.8,
        1.0,
        1.25,
        1.5,
        1.75,
        1.9,
    ]
    measured = [step_overshoot(v) for v in pts]
    worst = max(abs(m - overshoot_theory(v)) for v, m in zip(pts, measured))
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    ax.plot(u, 100 * np.array(theory), "-", label="theory e^(−|α|π/β)")
    ax.plot(pts, 100 * np.array(measured), "x", label="motionfx: step 200 px from x_U")
    ax.set_yscale("log")
    ax.set_ylim(0.1, 150)
    for name, v, dy in (
        ("deforming-ball", 0.286, 14),
        ("zoom-in", 0.0625, -22),
        ("zoom-out", -0.046875, 14),
    ):
        ax.annotate(
            name,
            (v, 100 * overshoot_theory(v)),
            textcoords="offset points",
            xytext=(-20, dy),
            fontsize=7,
            arrowprops={"arrowstyle": "-", "lw": 0.5},
        )
    ax.set_xlabel("u1 (v2)")
    ax.set_ylabel("overshoot of a step, %")
    ax.set_title("Ringing: the step response's overshoot against u1")
    ax.legend(loc="upper left")
    levels = {p: threshold_u1(p / 100) for p in (5, 10, 20, 50)}
    note = (
        f"Measured against theory: largest gap {worst:.1e} (absolute). Uniform flow and the "
        f"limit u1 → 0 give e^(−π) = {100 * math.exp(-math.pi):.1f} %; contractions stay "
        f"below it (they damp faster); expansions pass 5 % at u1 = {levels[5]:.3f}, 10 % at "
        f"{levels[10]:.3f}, 20 % at {levels[20]:.3f}, 50 % at {levels[50]:.3f}."
    )
    return save_plot(fig, "overshoot.png"), note, levels


# --------------------------------------------------------------------------------------------
# Image figures


def fig_transfer() -> tuple[str, str]:
    """The uniform-flow transfer function H(ω) = 1/(1 + iuω − (uω)²/2) against the exact warp
    (contrast 1, delay u), as functions of the texture's period P = 2π/ω for a few |u|, and
    checked here on one sinusoid through the filter."""
    periods = np.geomspace(2.0, 200.0, 400)
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.4))
    for u in (1.0, 3.0, 5.0, 10.0):
        z = u * 2 * np.pi / periods
        h = 1.0 / (1.0 + 1j * z - z * z / 2.0)
        left.semilogx(periods, np.abs(h), label=f"|u| = {u:g} px")
        right.semilogx(periods, -np.angle(h) / (2 * np.pi / periods) / u, label=f"|u| = {u:g} px")
    left.axhline(0.5, color="0.5", lw=0.8, ls="--")
    left.set(xlabel="texture period P (px)", ylabel="contrast |H| (exact warp: 1)")
    left.set_title("contrast 1/√(1 + (uω)⁴/4)")
    right.set(xlabel="texture period P (px)", ylabel="delay / u (exact warp: 1)")
    right.set_title("delay atan2(uω, 1 − (uω)²/2)/ω")
    left.legend(loc="lower right")
    # one point checked through the filter itself: u = 3, P = 20
    omega = 2 * np.pi / 20.0
    x = np.arange(4000, dtype=np.float64)
    out = green_filter_1d(np.cos(omega * x), Flow1D(3.0))[600:3400]
    basis = np.stack([np.cos(omega * x[600:3400]), np.sin(omega * x[600:3400])], axis=1)
    a, b = np.linalg.lstsq(basis, out - out.mean(), rcond=None)[0]
    measured = math.hypot(a, b) / np.sinc(1 / 20.0) ** 2
    left.plot([20.0], [measured], "ko", ms=4)
    right.plot([20.0], [math.atan2(b, a) / omega / 3.0], "ko", ms=4)
    note = (
        f"The dots: a 20 px sinusoid through `green_filter_1d` with u = 3, contrast "
        f"{measured:.4f} (after the piecewise-linear reading's sinc²) and delay "
        f"{math.atan2(b, a) / omega:.3f} px, on the curves. At u = 3 detail under 10.1 px "
        'loses half its contrast: the paper\'s "u0 ≤ 3 px gives negligible blur" (Fig. 9) '
        "holds for smooth images, not for fine texture (docs/operator.md, section 5)."
    )
    return save_plot(fig, "transfer.png"), note


def strip(tiles, name: str) -> str:
    return save_image(compare_grid(tiles, columns=len(tiles)), name)


def keyframes(preset_name: str, wanted: list[int]):
    """The input and the rendered frames of ``preset_name`` that are keyframes ``wanted``."""
    preset = resolve_preset(preset_name)
    schedule = preset.schedule()
    frames = list(motionfx.render_frames(preset))
    image = motionfx.read_image(preset.sample)
    out = [("input", image)]
    for k in wanted:
        index = next(f.index for f in schedule if f.keyframe == k)
        flow = schedule[index]
        out.append((_label(flow), frames[index]))
    return out


def _label(frame) -> str:
    parts = []
    for axis, flow in (("x", frame.x), ("y", frame.y)):
        if flow is not None:
            parts.append(f"{axis}: {flow.u0:g}, {flow.u1:.3g}")
    return "; ".join(parts)


def fig6() -> tuple[str, str]:
    image = motionfx.read_image(resolve_preset("translation-a").sample)
    x = Flow1D(4.0, 0.001)
    tiles = [
        ("a original", image),
        ("b exact", exact_warp(image, x=x)),
        ("c Green", green_filter(image, x=x)),
    ]
    return strip(tiles, "fig6.png"), ""


def fig7() -> tuple[str, str]:
    image = motionfx.read_image(resolve_preset("zoom-in").sample)
    flow = Flow1D.from_fixed_point(-8.0, 64.0)
    tiles = [
        ("input", image),
        ("exact", exact_warp(image, flow, flow)),
        ("input", image),
        ("Green", green_filter(image, flow, flow)),
    ]
    return strip(tiles, "fig7.png"), f"u1 = −u0/x_U = {flow.u1:g}."


def fig8() -> tuple[str, str]:
    preset = load_preset(PRESETS_DIR / "extra" / "fig8.yaml")
    index = next(f.index for f in preset.schedule() if f.keyframe == 1)
    frame = preset.schedule()[index]
    image = motionfx.read_image(preset.sample)
    n = len(preset.schedule())
    tiles = [
        (label, apply_method(m, image, frame.x, frame.y, index, n, preset.method_options(m)))
        for label, m in (
            ("a Acha-Peleg", "acha-peleg"),
            ("b Martinsen", "martinsen"),
            ("c Green", "green"),
        )
    ]
    return save_image(still_figure(tiles), "fig8.png"), ""


def preset_figure(number: int, name: str, wanted: list[int]) -> tuple[str, str]:
    return strip(keyframes(name, wanted), f"fig{number}.png"), ""


def fig17() -> tuple[str, str]:
    case = next(c for c in CASES if c.key == "extra")
    image = motionfx.read_image(resolve_preset("zoom-in").sample)
    return strip(
        [("a original", image), ("b Green", green_filter(image, case.x, case.y))], "fig17.png"
    ), ""


# --------------------------------------------------------------------------------------------
# paper.md

CAPTIONS = {
    2: "Application of the operator M_U, for (u0, u1) = (2/3, −1/3), to the function "
    "f1(x) = sin(x²)/x (circles). The resulting signal, f2(x) = M_U[f1](x) = "
    "sin((x−u0)/(1+u1))/((x−u0)/(1+u1)), …",
    3: "G+ filter plotted as function of x, for ξ = 0. Parameter values: u0 = 0.1 and u1 = 0.002",
    4: "Illustrating the roles of the G+ and G− filters in motion simulation. a Expansion, "
    "with u0 > 0 and u1 > 0: the central plot shows G+(x, ξ), and the lower plot shows "
    "G−(x, ξ), as functions of ξ, for a fixed x. b Contraction, with u0 > 0 and u1 < 0: "
    "similarly as in a, but with G− in the central plot and G+ in the lower one",
    5: "Plots of f1(x) = sin(x²)/x (circles), f2(x) = M_U[f1](x) (continuous line), and "
    "f1 * G (crosses), for parameters u0 = 2/3 and u1 = −1/3",
    6: "Example of motion synthesis through affine matching (2D translation). a Original "
    "image. b Motion synthesized via exact matching. c Motion synthesized via the G-filter. "
    "The parameters in both cases were (u0, u1) = (4, 0.001)",
    7: "Example of motion synthesis through affine matching (zoom). The second image of the "
    "pair on the left has been synthesized via exact matching, while the one on the right "
    "was generated via Green's functions. The parameters in both cases were "
    "(u0, u1, x_U) = (−8, 0.125, 64) (horizontal motion) and (v0, v2, y_V) = "
    "(−8, 0.125, 64) (vertical motion)",
    8: "Zoom motion blur: a Acha–Peleg model, for (u0, u1, x_U) = (v0, v2, y_V) = "
    "(−4, 0.0625, 64), and gaussian standard deviation of 5 pixels. b Model by Martinsen "
    "et al., with center (cx, cy) = (64, 64) and blur length γ = 7. c Green's function "
    "approach with (u0, u1, x_U) = (v0, v2, y_V) = (−4, 0.0625, 64)",
    9: "Motion simulation with u1 = 0 (U(x) = u0). From top to bottom: input image and "
    "G_u-filtered sequence for parameter values u0 = 3 and u0 = 6, with θ = 0°",
    10: "2D translation A. From top to bottom: input image and G-filtered sequence for "
    "parameter values (u0, u1) = (4, 0.004), and (7, 0.007). The singular point, "
    "x_U = −1000, lies outside the image",
    11: "2D translation B. From top to bottom: input image and G-filtered sequence for "
    "parameter values (u0, u1) = (−2, 0.008) plus (v0, v2) = (−1, 0.004), for the second "
    "frame; and (u0, u1) = (−8, 0.031) plus (v0, v2) = (−4, 0.016), for the fourth frame",
    12: "Pulsating heart. From top to bottom: input image and G-filtered sequence for "
    "parameter values (u0, u1) = (−2, 0.015) and (2, −0.015). The singular point, "
    "x_U = 137, lies at the center of the image",
    13: "Zoom-out. From top to bottom: input image and G-filtered sequence for parameter "
    "values (u0, u1) = (v0, v2) = (2, −0.03) (second frame), and (u0, u1) = (v0, v2) = "
    "(3, −0.044) (third frame), with x_U = y_V = 64",
    14: "Zoom-in. From top to bottom. input image and G-filtered sequence for parameter "
    "values (u0, u1) = (v0, v2) = (−2, 0.031) (second frame), and (u0, u1) = (v0, v2) = "
    "(−4, 0.063) (third frame), with x_U = y_V = 64",
    15: "Deforming ball. From top to bottom: input image and G-filtered sequence for "
    "parameter values (u0, u1) = (−16, 0.286) and (16, −0.286), with x_U = 56",
    16: "Funny eye. From top to bottom: input image and G-filtered sequence for parameter "
    "values (u0, u1, x_U) = (−2, 0.022, 92) (horizontal) plus (v0, v2, y_V) = "
    "(2, −0.026, 78) (vertical), for the second frame; and (u0, u1, x_U) = "
    "(−6, 0.065, 92) (horizontal) plus (v0, v2, y_V) = (6, −0.077, 78) (vertical), for "
    "the third frame",
    17: "Additional test: a Original image. b G-filtered image, for parameters "
    "(u0, u1, x_U) = (2, −0.031, 64)",
}

SAMPLES = "Different image (see above)."

DIFFERS = {
    2: "Same function, parameters and fixed point. The paper's caption prints "
    "M_U[f1] = sin(s)/s with s = (x − u0)/(1 + u1), without the square of f1; Fig. 5's "
    "caption has it, and M_U[f1] = f1(s) needs it: the square is used here. The x range "
    "is not printed: [0.5, 4] is used.",
    3: "Same parameters. The paper plots G+ only; here the closed form of eq. (12) and "
    "motionfx's impulse response lie on top of each other. The x range is chosen to show "
    "the whole kernel (it is about 4·U(0) long).",
    4: "The paper's panels are schematic (no parameters printed); here u0 = 1, u1 = ±0.25 "
    "are chosen and the kernels drawn to scale. The lower panels (x < x_U) use the mirror "
    "image of eq. (12) (what motionfx computes), not eqs. (14)–(15) as printed, which "
    "do not solve eq. (11) (see README.md).",
    5: "Same function and parameters; the crosses are motionfx's filter on a 0.001 grid. "
    "The curves meet at x_U = 2 as the paper says; near it f1 * G follows M_U[f1], away "
    "from it it lags, smooths and damps the fast oscillation (the blur the paper "
    "describes).",
    6: "Same parameters, applied along x only (the caption gives (u0, u1) only). " + SAMPLES,
    7: "Same parameters. " + SAMPLES,
    8: "Same parameters (bundled Fig. 8 comparison preset), with the enlarged upper-right "
    "corners d–f below. " + SAMPLES,
    9: "The uniform-flow preset; frames u0 = 3 and 6 as in the caption. " + SAMPLES,
    10: "The translation-a preset; frames (4, 0.004) and (7, 0.007). The paper does not print "
    "the image size: the preset uses 192×128. " + SAMPLES,
    11: "The translation-b preset; the second and fourth frames. Image size not printed "
    "(192×128 here). " + SAMPLES,
    12: "The pulsating-heart preset; its two keyframes. The paper prints the size as 254×273 "
    "but puts x_U = 137 at the centre and (cx, cy) = (137, 127): the image is 273 wide, "
    "254 high. The preset uses u0 and x_U, so u1 = 0.0146 (printed 0.015). " + SAMPLES,
    13: "The zoom-out preset; its two keyframes. The third frame's printed u1 = −0.044 is "
    "6.5 % from −u0/x_U = −0.0469: the preset keeps u0 and x_U (Table 1's estimate, "
    "−0.0467, agrees with −3/64). " + SAMPLES,
    14: "The zoom-in preset; its two keyframes. " + SAMPLES,
    15: "The deforming-ball preset; keyframes (−16, 0.286) and (16, −0.286). At u1 = 0.286 a "
    "step overshoots by 9 % (see the ringing figure below): the halo at the ball's edge "
    "is the Green's function's, not a bug. " + SAMPLES,
    16: "The funny-eye preset; keyframes 1 and 3 (the paper's second and third frames). " + SAMPLES,
    17: "The validation case of Table 6 on the zoom sample, horizontal only. " + SAMPLES,
}


TABLE_CAPTIONS = {
    "zoom-out": "Table 1 Zoom-out (Fig. 13). “We see that a very good correspondence is "
    "obtained in this case, for all the parameters.”",
    "zoom-in": "Table 2 Zoom-in (Fig. 14). “Again, the estimated and input parameters are very "
    "consistent.”",
    "funny-eye": "Table 3 Funny eye (Fig. 16). “Again, the correspondence is fairly good.”",
    "heart": "Table 4 Pulsating heart (Fig. 12). “The data are inconsistent.”",
    "ball": "Table 5 Deforming ball (Fig. 15). “Again, the data are not consistent, although "
    "the errors are somewhat smaller than in the pulsating heart experiment.”",
    "extra": "Table 6 Additional test (Fig. 17). “… which, in this case, prove fairly consistent.”",
}

ESTIMATOR_NAMES = ("motionfx", "ECC (frame as template)", "ECC (input as template)")


def _signed(value: float, reference: float) -> float:
    """Signed relative error of the magnitude, in % (+ = larger than the input)."""
    return 100.0 * (abs(value) - abs(reference)) / abs(reference)


def table_section(case, estimates) -> list[str]:
    given = given_parameters(motionfx.FrameFlow(case.x, case.y, 0))
    paper = paper_estimate(case.key)
    info = PAPER_TABLES[case.key]
    green = estimates["green"]
    lines = [
        f"### {case.title}",
        "",
        f"> **Paper:** {TABLE_CAPTIONS[case.key]}",
        "",
        f"The paper's printed input: {info['input']}; its centre (cx, cy) = "
        f"{info['centre']}. Estimates in eq. (16)'s terms (the paper's converted with "
        "eq. 24), from the Green's frame.",
        "",
        "| parameter | input used | paper (Black) | " + " | ".join(ESTIMATOR_NAMES) + " |",
        "|---|---|---|---|---|---|",
    ]
    for p in ("u0", "u1", "u2", "v0", "v1", "v2"):
        lines.append(
            f"| {p} | {given[p]:.6g} | {paper[p]:.6g} | "
            + " | ".join(f"{green[n][p]:.6g}" for n in ESTIMATOR_NAMES)
            + " |"
        )
    lines.append("")
    return lines


def tables_summary(results) -> list[str]:
    lines = [
        "| table | parameter | paper (Black) | motionfx and ECC, Green's frame | "
        "same three, exact warp |",
        "|---|---|---|---|---|",
    ]
    for case in CASES:
        estimates = results[case.key]
        given = given_parameters(motionfx.FrameFlow(case.x, case.y, 0))
        paper = paper_estimate(case.key)
        for p in ("u1", "v2"):
            if given[p] == 0.0:
                continue
            ours = [_signed(estimates["green"][n][p], given[p]) for n in ESTIMATOR_NAMES]
            exact = [_signed(estimates["exact"][n][p], given[p]) for n in ESTIMATOR_NAMES]
            lines.append(
                f"| {PAPER_TABLES[case.key]['table']} ({case.key}) | {p} | "
                f"{_signed(paper[p], given[p]):+.1f} % | {min(ours):+.1f} to "
                f"{max(ours):+.1f} % | {min(exact):+.1f} to {max(exact):+.1f} % |"
            )
    return lines + [""]


TABLE_NOTES = (
    "The paper's estimates come from Michael Black's program on the authors' frames; ours "
    "from three estimators on frames rendered from the bundled samples, so the numbers can "
    "only be compared in pattern. The summary gives the error of |u1| and |v2| against the "
    "input the presets use (u0 and x_U; + = a larger magnitude). Where the paper found "
    "agreement (Tables 1, 2, 6) ours agree too, within a few percent. Where it did not (the "
    "funny eye's 19–24 % low, the heart and the ball on black backgrounds, which it calls "
    "inconsistent) ours come within 6 % of the input, the ball's within 12 %, and the exact "
    "warp's frames are recovered to 0.4 % by all three "
    "estimators: the black background by itself does not stop an estimator. The ball is "
    "where our estimators disagree most with each other; docs/validation.md says why (its "
    "Green's frame is not an affine warp of the input) and adds two estimators (ECC on "
    "textured pixels, a DIS-flow affine fit) whose controls scatter more, the DIS fit's by "
    "±5 %, and which do not all put the Green's frames above the input. Why the paper's "
    "Table 3 is 19–24 % low is not explained."
)


# --------------------------------------------------------------------------------------------
# Beyond the paper: 2D affine motion (issue 22)

AFFINE_TEXT = (
    "The paper's conclusions name the extension to 2D affine matching as future work; its "
    "eq. (16) writes the flow, [U, V] = b + A·[x, y]. `motionfx.affine_green_filter` factors "
    "I + A into a separable scale and three shears (docs/operator.md, section 6), each an "
    "exact 1D Green's pass with its own uniform flow per line, so that nothing is "
    "resampled. A rotation about a point is a roll; with a zoom it is a spiral."
)


def fig_affine_rotation() -> tuple[str, str]:
    from motionfx.engine.affine import affine_green_filter, exact_affine_warp, rotation_flow

    image = motionfx.read_image(resolve_preset("zoom-in").sample)
    h, w = image.shape[:2]
    centre = ((w - 1) / 2, (h - 1) / 2)
    tiles = [("input", image)]
    for angle, scale in ((4.0, 1.0), (10.0, 1.0), (10.0, 1.08)):
        A, b = rotation_flow(angle, centre, scale)
        name = f"{angle:g}°" + (f", ×{scale:g}" if scale != 1.0 else "")
        tiles += [(f"exact {name}", exact_affine_warp(image, A, b))]
        tiles += [(f"Green {name}", affine_green_filter(image, A, b))]
    note = (
        "Rotations by 4° and 10° per frame, and 10° with a zoom of 1.08 (a vortex), about the "
        "centre: the exact warp beside the Green's frame. The blur grows with the distance "
        "from the centre, which stays sharp."
    )
    return strip(tiles, "affine-rotation.png"), note


def _blur_orientation(angle: float, radius: float, n: int = 16) -> list[tuple[float, float]]:
    from motionfx.engine.affine import affine_green_filter, exact_affine_warp, rotation_flow

    rng = np.random.default_rng(1)
    f1 = cv2.GaussianBlur(rng.random((192, 256)), (0, 0), 1.2) * 255.0
    h, w = f1.shape
    cr, cc = (h - 1) / 2, (w - 1) / 2
    A, b = rotation_flow(angle, (cc, h - 1 - cr))
    gy, gx = np.gradient(affine_green_filter(f1, A, b) - exact_affine_warp(f1, A, b))
    found = []
    for k in range(n):
        phi = 2 * math.pi * k / n
        r, c = int(round(cr - radius * math.sin(phi))), int(round(cc + radius * math.cos(phi)))
        tangent = math.degrees(math.atan2(-math.cos(phi), -math.sin(phi))) % 180.0
        win = (slice(r - 12, r + 13), slice(c - 12, c + 13))
        jxx, jyy, jxy = (gx[win] ** 2).sum(), (gy[win] ** 2).sum(), (gx[win] * gy[win]).sum()
        got = math.degrees(0.5 * math.atan2(2 * jxy, jxx - jyy)) % 180.0
        found.append(
            (
                abs((got - tangent + 90.0) % 180.0 - 90.0),
                math.hypot(jxx - jyy, 2 * jxy) / (jxx + jyy),
            )
        )
    return found


def fig_affine_blur() -> tuple[str, str]:
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8.0, 3.0))
    positions = [360.0 * k / 16 for k in range(16)]
    worst_axes = 0.0
    for angle in (3.0, 6.0, 10.0):
        found = _blur_orientation(angle, 40.0)
        ax1.plot(positions, [e for e, _ in found], "o-", label=f"{angle:g}°/frame")
        ax2.plot(positions, [c for _, c in found], "o-", label=f"{angle:g}°/frame")
        worst_axes = max(worst_axes, max(found[k][0] for k in range(0, 16, 4)))
    ax1.set_xlabel("position around the centre, degrees")
    ax1.set_ylabel("blur direction − tangent, degrees")
    ax2.set_xlabel("position around the centre, degrees")
    ax2.set_ylabel("coherence of the blur")
    for ax in (ax1, ax2):
        ax.set_xticks(range(0, 361, 45))
    ax1.legend(loc="upper right")
    note = (
        "Blur orientation from the structure tensor of (Green − exact warp) on a fine "
        "isotropic texture, 25×25 windows at 16 positions on a circle of radius 40 px. On "
        f"the axes (0°, 90°, 180°, 270°) the blur is within {worst_axes:.0f}° of the "
        "rotation's tangent and line-like; between them it is a blur along columns followed "
        "by one along rows, not a diagonal line: the coherence drops and the direction is "
        "not reliable. This is the price of axis-wise passes without resampling."
    )
    return save_plot(fig, "affine-blur.png"), note


def affine_section() -> list[str]:
    rot, rot_note = fig_affine_rotation()
    blur, blur_note = fig_affine_blur()
    return [
        "## Beyond the paper: 2D affine",
        "",
        AFFINE_TEXT,
        "",
        f"![rotation]({rot})",
        "",
        rot_note,
        "",
        f"![blur orientation]({blur})",
        "",
        blur_note,
        "",
    ]


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    doc = [
        "# The paper, figure by figure",
        "",
        "Generated by `make figures` (`docs/make_figures.py`): every figure and table of the",
        "paper that motionfx can reproduce, beside the paper's caption, with what differs and",
        "why. The plots are computed with motionfx's public API and matplotlib; the image",
        "figures are rendered from the bundled presets (`resolve_preset(name)`). Regenerating",
        "gives byte-identical files (no timestamps or software tags in the PNGs) with the same",
        "matplotlib, FreeType and OpenCV versions, on any x86-64 CPU for the image figures",
        "(the filter and the exact warp are compiled float loops, checked compiled for the",
        "baseline x86-64 by `make test-cpu`; `cv2.warpAffine`, used before, rounded differently",
        "on its vectorised and scalar paths). The estimates of the tables use OpenCV and may",
        "differ in the 5th–6th significant digit from one CPU to another (docs/validation.md).",
        "Other library versions may move antialiased pixels of the plots",
        f"(made with matplotlib {matplotlib.__version__}, OpenCV {cv2.__version__}).",
        "",
        "Fig. 1 (a sketch of expansion and contraction) has no data and is not redrawn.",
        "",
        "The image figures (6–17) use the bundled samples, not the paper's images, which are",
        "not available: photographs from scikit-image's data and drawn figures, at the paper's",
        "sizes (samples/README.md). They can be compared with the paper in what the motion",
        "does (direction, fixed point, where the blur grows), not pixel by pixel.",
        "",
    ]
    figures = [
        (2, fig2),
        (3, fig3),
        (4, fig4),
        (5, fig5),
        (6, fig6),
        (7, fig7),
        (8, fig8),
        (9, lambda: preset_figure(9, "uniform-flow", [3, 6])),
        (10, lambda: preset_figure(10, "translation-a", [4, 7])),
        (11, lambda: preset_figure(11, "translation-b", [1, 3])),
        (12, lambda: preset_figure(12, "pulsating-heart", [1, 2])),
        (13, lambda: preset_figure(13, "zoom-out", [1, 2])),
        (14, lambda: preset_figure(14, "zoom-in", [1, 2])),
        (15, lambda: preset_figure(15, "deforming-ball", [1, 8])),
        (16, lambda: preset_figure(16, "funny-eye", [1, 3])),
        (17, fig17),
    ]
    for number, make in figures:
        path, note = make()
        doc += [
            f"## Fig. {number}",
            "",
            f"![Fig. {number}]({path})",
            "",
            f"> **Paper:** {CAPTIONS[number]}",
            "",
            f"**Here:** {DIFFERS[number]}" + (f" {note}" if note else ""),
            "",
        ]
    path, note, levels = fig_overshoot()
    doc += [
        "## Ringing: the step response's overshoot (not in the paper)",
        "",
        f"![overshoot]({path})",
        "",
        "The Green's function is a damped sinusoid in the log-distance, so a step "
        "overshoots by e^(−|α|π/β), α = 1/2 − 1/u1, β = √(1 + u1 − u1²/4)/|u1|. "
        f"{note}",
        "",
    ]
    doc += affine_section()
    path, note = fig_transfer()
    doc += [
        "## The error model: the transfer function (not in the paper)",
        "",
        f"![transfer function]({path})",
        "",
        "For uniform flow u the filter multiplies cos(ωx) by H(ω) = 1/(1 + iuω − (uω)²/2): "
        "its contrast falls to 1/√(1 + (uω)⁴/4) and it is delayed by −arg H/ω, up to 11.8 % "
        f"more than the exact warp's u while uω < 2.08, less beyond. {note}",
        "",
    ]
    doc += [
        "## Eq. (22) and the separable filter (not in the paper)",
        "",
        "The separable filter G1·G2 (eq. 22's kernel) is the Green's function of the product "
        "operator (1 + A_x)(1 + A_y), A_x = (U²/2)∂xx + U∂x, A_y = (V²/2)∂yy + V∂y, not of "
        "eq. (22) as printed, 1 + A_x + A_y, which lacks the cross term A_x·A_y (of fourth "
        "order in the flow). Measured by fourth-order finite differences on a Gaussian (σ = "
        "16 and 20 px) moved by flows of 2–6 px: a residual of 7.6 % and 7.0 % of max|f2 − "
        "f1| in eq. (22), 0.16 % and 0.12 % in the product operator, the floor of the "
        "differences and of the piecewise-linear input (tests/test_transfer.py; "
        "docs/operator.md, section 6). The kernel eq. (22) gives, G1·G2, is what motionfx "
        "computes, so the figures and tables above and below follow from it; what does not "
        "hold is the differential equation (22) says that kernel solves.",
        "",
    ]
    results = {case.key: case_estimates(case) for case in CASES}
    doc += ["## Tables 1–6", "", TABLE_NOTES, ""] + tables_summary(results)
    for case in CASES:
        doc += table_section(case, results[case.key])
    (DOCS / "paper.md").write_text("\n".join(doc).rstrip("\n") + "\n", encoding="utf-8")
    print(f"wrote {DOCS / 'paper.md'} and {len(list(OUT.glob('*.png')))} images in {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
