"""Build docs/aliasing.png: fine texture near a zoom-out's fixed point (docs/operator.md, sec. 5).

``python docs/make_aliasing_figure.py`` (``make figures`` runs it). A sinusoid of f cycles/px
(8 phases) on a 256-sample line, under the zoom-out preset's last slope u1 = −3/64 about
x_U = 128.37; the error of each result against the analytic warp
cos(2πf·(x_U + (x − x_U)/(1 + u1)) + φ), the band-limited answer. "Operator on the continuous
input" is the same exact pass on 32 analytic samples per pixel: what is left there is the
operator's own blur and delay (the transfer function); the rest is the reading of 1-px samples
as linear between them. Left: RMS in 2-px rings against the distance to x_U, at f = 0.3.
Right: RMS within 3 px of x_U against f. Prints the figures it plots.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from motionfx import Flow1D, exact_warp, green_filter, green_filter_1d  # noqa: E402
from motionfx.engine.oversample import green_filter_oversampled  # noqa: E402

N, FINE = 256, 32
X = np.arange(N, dtype=np.float64)
PHASES = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
FLOW = Flow1D(3 / 64 * 128.37, -3 / 64)
XU = 128.37


def sine(x, f, phase):
    return np.cos(2 * np.pi * f * x + phase)


def results(f: float, phase: float) -> dict[str, np.ndarray]:
    row = sine(X, f, phase)[None, :]
    fine = np.arange(FINE * (N - 1) + 1) / FINE
    out = {
        "Green's filter (plain)": green_filter(row, x=FLOW)[0],
        "exact warp (linear interpolation)": exact_warp(row, x=FLOW)[0],
        "oversample: 2": green_filter_oversampled(row, x=FLOW, factor=2)[0],
        "oversample: 4": green_filter_oversampled(row, x=FLOW, factor=4)[0],
        "operator on the continuous input": green_filter_1d(
            sine(fine, f, phase), Flow1D(FINE * FLOW.u0, FLOW.u1)
        )[::FINE],
    }
    exact = sine(XU + (X - XU) / (1.0 + FLOW.u1), f, phase)
    return {k: v - exact for k, v in out.items()}


def main() -> None:
    styles = {
        "Green's filter (plain)": dict(color="C3", lw=2),
        "exact warp (linear interpolation)": dict(color="0.4", ls="--"),
        "oversample: 2": dict(color="C1"),
        "oversample: 4": dict(color="C0", lw=2),
        "operator on the continuous input": dict(color="k", ls=":"),
    }
    errors = [results(0.3, p) for p in PHASES]
    d = np.abs(X - XU)
    edges = np.arange(0.0, 62.0, 2.0)
    fig, (left, right) = plt.subplots(1, 2, figsize=(10.0, 3.8))
    for name, style in styles.items():
        rms = [
            np.sqrt(np.mean([np.mean(e[name][(d >= a) & (d < a + 2)] ** 2) for e in errors]))
            for a in edges
        ]
        left.plot(edges + 1.0, rms, label=name, **style)
    left.set(xlabel="distance to x_U (px)", ylabel="RMS against the analytic warp")
    left.set_title("0.3 cycles/px, zoom-out u1 = −3/64")
    freqs = np.array([0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4])
    near = d <= 3
    table = {name: [] for name in styles}
    for f in freqs:
        errs = [results(f, p) for p in PHASES]
        for name in styles:
            table[name].append(np.sqrt(np.mean([np.mean(e[name][near] ** 2) for e in errs])))
    for name, style in styles.items():
        right.semilogy(freqs, table[name], label=name, **style)
    right.set(xlabel="pattern frequency f (cycles/px)", ylabel="RMS within 3 px of x_U")
    right.set_title("near the fixed point")
    right.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    path = ROOT / "docs" / "aliasing.png"
    fig.savefig(path, dpi=100, metadata={"Software": None})
    print(f"wrote {path.relative_to(ROOT)}")
    for name in styles:
        print(f"{name:36}", " ".join(f"{v:.4f}" for v in table[name]), "(f =", *freqs, ")")


if __name__ == "__main__":
    main()
