#!/usr/bin/env python3
"""The probe-length study (issue 15, item 2): peak and width of the bottom response against
the probe rule l = window_over_z * z, per size, against the isotropic elastic solution smoothed
by the same window, and how well the sizes collapse.

Reads a merged study whose grid varies `response.window_over_z` over sizes (e.g.
docs/studies/probe-length.toml after `granresp study run` and `granresp study merge`):
`results.csv` (peak, FWHM and their errors per window and size) and `ensembles/` (the
ensemble profiles). For each window it runs `granresp elastic --window-over-z W` (isotropic,
nu = 1/3, no-slip bottom) and `--window-over-h 0` (no smoothing) for the elastic peak and
FWHM, and measures the collapse of the bottom profiles h d(sigma_zz)/F0 against x/h over the
sizes: the RMS over x of their spread (standard deviation across sizes) divided by the mean
peak. Writes <out>/probe_length.csv and <out>/probe_length.{svg,png}.

Needs numpy and matplotlib. Usage:
  tools/science/probe_length.py STUDY_OUT --granresp target/release/granresp [--out DIR]
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

import numpy as np


def elastic(granresp: str, window: list[str]) -> tuple[float, float]:
    """Peak and FWHM (over h) of the elastic bottom profile with the given window option."""
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([granresp, "elastic", *window, "--out", d], check=True, capture_output=True)
        rows = list(csv.DictReader(open(Path(d) / "elastic.csv")))
    x = np.array([float(r["x_over_h"]) for r in rows])
    s = np.array([float(r["sigma_zz"]) for r in rows])
    return float(s.max()), fwhm(x, s)


def fwhm(x: np.ndarray, s: np.ndarray) -> float:
    """Full width at half maximum of a single-peaked profile, linearly interpolated."""
    k = int(np.argmax(s))
    half = s[k] / 2.0
    left = next(i for i in range(k, 0, -1) if s[i - 1] < half)
    right = next(i for i in range(k, len(s) - 1) if s[i + 1] < half)
    xl = x[left - 1] + (half - s[left - 1]) * (x[left] - x[left - 1]) / (s[left] - s[left - 1])
    xr = x[right] + (s[right] - half) * (x[right + 1] - x[right]) / (s[right] - s[right + 1])
    return float(xr - xl)


def bottom_profiles(study: Path):
    """{window: {n_grains: {x_over_h: mean}}} of the bottom sigma_zz ensembles."""
    out: dict = defaultdict(dict)
    for f in sorted((study / "ensembles").glob("*.csv")):
        rows = [r for r in csv.DictReader(open(f)) if r["component"] == "sigma_zz" and float(r["depth_over_h"]) == 1.0]
        if not rows:
            continue
        # file names carry the combination and size, e.g. window_over_z0.77-N400.csv
        stem = f.stem
        w = float(stem.split("window_over_z")[1].split("-")[0])
        n = int(stem.rsplit("-N", 1)[1])
        out[w][n] = {round(float(r["x_over_h"]), 9): float(r["mean"]) for r in rows}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", type=Path)
    ap.add_argument("--granresp", default="granresp")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    out = a.out or a.study
    out.mkdir(parents=True, exist_ok=True)
    res = list(csv.DictReader(open(a.study / "results.csv")))
    windows = sorted({float(r["response.window_over_z"]) for r in res})
    sizes = sorted({int(r["n_grains"]) for r in res})
    prof = bottom_profiles(a.study)
    point_peak, point_fwhm = elastic(a.granresp, ["--window-over-h", "0"])
    rows = []
    for w in windows:
        e_peak, e_fwhm = elastic(a.granresp, ["--window-over-z", f"{w}"])
        by_n = prof.get(w, {})
        spread = float("nan")
        if len(by_n) > 1:
            xs = sorted(set.intersection(*(set(p) for p in by_n.values())))
            m = np.array([[by_n[n][x] for x in xs] for n in sorted(by_n)])
            spread = float(np.sqrt(np.mean(np.var(m, axis=0))) / np.mean(m.max(axis=1)))
        for r in res:
            if float(r["response.window_over_z"]) != w:
                continue
            rows.append(
                {
                    "window_over_z": w,
                    "n_grains": int(r["n_grains"]),
                    "realizations": int(r["realizations"]),
                    "points": int(r["points"]),
                    "peak": float(r["peak"]),
                    "peak_stderr": float(r["peak_stderr"]),
                    "fwhm_over_h": float(r["fwhm_over_h"]),
                    "fwhm_stderr": float(r["fwhm_stderr"]),
                    "elastic_peak": e_peak,
                    "elastic_fwhm_over_h": e_fwhm,
                    "collapse_spread": spread,
                }
            )
    with (out / "probe_length.csv").open("w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    print(f"elastic point values (no smoothing): peak {point_peak:.4f}, FWHM {point_fwhm:.4f} h")
    for r in rows:
        print(
            f"l/z {r['window_over_z']:<5g} N {r['n_grains']:>5}: peak {r['peak']:.3f} +- {r['peak_stderr']:.3f}, "
            f"FWHM {r['fwhm_over_h']:.3f} +- {r['fwhm_stderr']:.3f} h; elastic {r['elastic_peak']:.3f}, "
            f"{r['elastic_fwhm_over_h']:.3f} h; collapse spread {r['collapse_spread']:.3f}"
        )
    plot(out, rows, windows, sizes, point_peak, point_fwhm)
    return 0


def plot(out, rows, windows, sizes, point_peak, point_fwhm):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for n in sizes:
        r = [x for x in rows if x["n_grains"] == n]
        w = [x["window_over_z"] for x in r]
        axes[0].errorbar(w, [x["peak"] for x in r], [x["peak_stderr"] for x in r], marker="o", capsize=2, label=f"N = {n}")
        axes[1].errorbar(
            w, [x["fwhm_over_h"] for x in r], [x["fwhm_stderr"] for x in r], marker="o", capsize=2, label=f"N = {n}"
        )
    e = [x for x in rows if x["n_grains"] == sizes[0]]
    w = [x["window_over_z"] for x in e]
    axes[0].plot(w, [x["elastic_peak"] for x in e], "k--", label="elastic, same window")
    axes[0].axhline(point_peak, color="grey", lw=0.8, label="elastic, point values")
    axes[1].plot(w, [x["elastic_fwhm_over_h"] for x in e], "k--", label="elastic, same window")
    axes[1].axhline(point_fwhm, color="grey", lw=0.8, label="elastic, point values")
    axes[2].plot(w, [x["collapse_spread"] for x in e], "o-")
    axes[0].set_ylabel(r"bottom peak of h $\Delta\sigma_{zz}$ / $F_0$")
    axes[1].set_ylabel("bottom FWHM / h")
    axes[2].set_ylabel("spread of the sizes / peak")
    for ax in axes:
        ax.set_xlabel("probe length l / z")
    axes[0].legend(fontsize=7)
    axes[2].set_title("collapse (lower is better)")
    fig.suptitle("probe length: linear response, every surface grain")
    fig.tight_layout()
    for ext in ("svg", "png"):
        fig.savefig(out / f"probe_length.{ext}", dpi=150)


if __name__ == "__main__":
    sys.exit(main())
