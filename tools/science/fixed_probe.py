#!/usr/bin/env python3
"""The probe-length study with a fixed probe length (issue 15, item 2): the bottom (z = h) and
bulk (z = h/2) responses measured with a probe of fixed length l = L <D> (L grain diameters)
on every size, instead of the paper's rule l = 0.77 z.

For each layer of a study (the `layer.ckpt` of its tasks, one per size and seed) and each L,
runs `granresp respond --method linear --depths D --window-over-z W` with W = L <D> / (D h),
h that layer's own height, so the probe is exactly L <D> long at z = D h; pools the layers of a
size (profiles weighted by their points; peak and FWHM errors combined from the layers'
jackknife errors), and compares with the isotropic elastic solution smoothed by the same window
(`granresp elastic --window-over-z`, which depends on l/z only). The collapse measure is the
one of tools/science/probe_length.py: the RMS over x of the spread (standard deviation across
sizes) of h d(sigma_zz)/F0 against x/h, over the mean peak. Writes <out>/fixed_probe.csv and
<out>/fixed_probe.{svg,png}.

Needs numpy and matplotlib. Usage:
  tools/science/fixed_probe.py STUDY_OUT --granresp target/release/granresp [--out DIR] [--lengths 0.5,1,2,3,4,6]
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from probe_length import elastic  # noqa: E402


def layers(study: Path) -> dict[int, list[tuple[Path, float, float]]]:
    """{n_grains: [(layer.ckpt, h, mean diameter)]}, one entry per seed (tasks of the same
    size and seed share their layer)."""
    by_n: dict[int, dict[int, tuple[Path, float, float]]] = defaultdict(dict)
    for task in sorted((study / "tasks").iterdir()):
        s = json.loads((task / "summary.json").read_text())
        n, seed = s["n_grains"], s["seeds"][0]
        d = s["h"][0] / s["h_over_mean_d"][0]
        by_n[n].setdefault(seed, (task / "layer.ckpt", s["h"][0], d))
    return {n: [v[k] for k in sorted(v)] for n, v in sorted(by_n.items())}


def respond(granresp: str, layer: Path, depth: float, window_over_z: float) -> dict:
    """The layer's linear response at one depth, {x_over_h: (mean, stderr, count)} of the
    ensemble h d(sigma_zz)/F0 over its surface grains."""
    with tempfile.TemporaryDirectory() as d:
        subprocess.run(
            [granresp, "respond", "--layer", str(layer), "--method", "linear", "--depths", f"{depth}",
             "--window-over-z", f"{window_over_z!r}", "--no-figures", "--quiet", "--out", d],
            check=True, capture_output=True,
        )
        rows = [r for r in csv.DictReader(open(Path(d) / "ensemble.csv")) if r["component"] == "sigma_zz"]
    prof = {round(float(r["x_over_h"]), 9): (float(r["mean"]), float(r["stderr"]), int(r["count"])) for r in rows}
    return prof


def peak_fwhm(x: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    """Peak and FWHM of a single-peaked profile (half-maximum crossings interpolated)."""
    from probe_length import fwhm

    return float(s.max()), fwhm(x, s)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", type=Path)
    ap.add_argument("--granresp", default="granresp")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--lengths", default="0.5,1,2,3,4,6", help="probe lengths L in mean grain diameters")
    a = ap.parse_args()
    out = a.out or a.study
    out.mkdir(parents=True, exist_ok=True)
    lengths = [float(v) for v in a.lengths.split(",")]
    by_n = layers(a.study)
    rows = []
    for depth in (1.0, 0.5):
        for L in lengths:
            pooled: dict[int, tuple[np.ndarray, np.ndarray]] = {}
            for n, ls in by_n.items():
                profs = []
                for ckpt, h, d in ls:
                    profs.append(respond(a.granresp, ckpt, depth, L * d / (depth * h)))
                xs = sorted(set.intersection(*(set(p) for p in profs)))
                counts = np.array([[p[x][2] for x in xs] for p in profs], dtype=float)
                means = np.array([[p[x][0] for x in xs] for p in profs])
                w = counts / counts.sum(axis=0)
                mean = (w * means).sum(axis=0)
                x = np.array(xs)
                pk, fw = peak_fwhm(x, mean)
                # Errors: the weighted jackknife over layers (each layer's peak and FWHM against
                # the pooled ones, weighted by its points as the pooled profile weights it).
                lp = [peak_fwhm(x, m) for m in means]
                wl = counts[:, 0] / counts[:, 0].sum()
                if len(ls) > 1:
                    pk_se = float(np.sqrt(np.sum(wl**2 * (np.array([p for p, _ in lp]) - pk) ** 2) * len(ls) / (len(ls) - 1)))
                    fw_se = float(np.sqrt(np.sum(wl**2 * (np.array([f for _, f in lp]) - fw) ** 2) * len(ls) / (len(ls) - 1)))
                else:
                    pk_se = fw_se = float("nan")
                pooled[n] = (x, mean)
                h_mean = float(np.mean([h for _, h, _ in ls]))
                d_mean = float(np.mean([d for _, _, d in ls]))
                rows.append({
                    "depth_over_h": depth, "probe_over_mean_d": L, "n_grains": n, "layers": len(ls),
                    "points": int(counts[:, 0].sum()), "l_over_z": L * d_mean / (depth * h_mean),
                    "peak": pk, "peak_stderr": pk_se, "fwhm_over_h": fw, "fwhm_stderr": fw_se,
                })
            xs = sorted(set.intersection(*(set(np.round(p[0], 9)) for p in pooled.values())))
            m = np.array([[dict(zip(np.round(p[0], 9), p[1]))[x] for x in xs] for p in pooled.values()])
            spread = float(np.sqrt(np.mean(np.var(m, axis=0))) / np.mean(m.max(axis=1)))
            for r in rows:
                if r["depth_over_h"] == depth and r["probe_over_mean_d"] == L:
                    r["collapse_spread"] = spread
                    e_pk, e_fw = elastic(a.granresp, ["--window-over-z", f"{r['l_over_z']!r}"]) if depth == 1.0 else (np.nan, np.nan)
                    r["elastic_peak"], r["elastic_fwhm_over_h"] = e_pk, e_fw
    with (out / "fixed_probe.csv").open("w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    for r in rows:
        print(
            f"z/h {r['depth_over_h']:<4g} l {r['probe_over_mean_d']:<4g}<D> N {r['n_grains']:>5} (l/z {r['l_over_z']:.3f}): "
            f"peak {r['peak']:.3f} +- {r['peak_stderr']:.3f}, FWHM {r['fwhm_over_h']:.3f} +- {r['fwhm_stderr']:.3f} h, "
            f"elastic {r['elastic_peak']:.3f} {r['elastic_fwhm_over_h']:.3f}; collapse spread {r['collapse_spread']:.3f}"
        )
    plot(out, rows, lengths, sorted(by_n))
    return 0


def plot(out, rows, lengths, sizes):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    bottom = [r for r in rows if r["depth_over_h"] == 1.0]
    for n in sizes:
        r = [x for x in bottom if x["n_grains"] == n]
        L = [x["probe_over_mean_d"] for x in r]
        axes[0].errorbar(L, [x["peak"] for x in r], [x["peak_stderr"] for x in r], marker="o", capsize=2, label=f"N = {n}")
        axes[1].errorbar(L, [x["fwhm_over_h"] for x in r], [x["fwhm_stderr"] for x in r], marker="o", capsize=2,
                         label=f"N = {n}")
        axes[0].plot(L, [x["elastic_peak"] for x in r], ":", color=axes[0].lines[-1].get_color(), lw=1)
        axes[1].plot(L, [x["elastic_fwhm_over_h"] for x in r], ":", color=axes[1].lines[-1].get_color(), lw=1)
    for depth, style in ((1.0, "o-"), (0.5, "s--")):
        r = [x for x in rows if x["depth_over_h"] == depth and x["n_grains"] == sizes[0]]
        axes[2].plot([x["probe_over_mean_d"] for x in r], [x["collapse_spread"] for x in r], style, label=f"z = {depth:g} h")
    axes[0].set_ylabel(r"bottom peak of h $\Delta\sigma_{zz}$ / $F_0$")
    axes[1].set_ylabel("bottom FWHM / h")
    axes[2].set_ylabel("spread of the sizes / peak")
    for ax in axes:
        ax.set_xlabel(r"fixed probe length l / $\langle D \rangle$")
    axes[0].legend(fontsize=7, title="dotted: elastic, same l/z", title_fontsize=7)
    axes[2].legend(fontsize=7)
    axes[2].set_title("collapse by h (lower is better)")
    fig.suptitle("fixed probe length: linear response, every surface grain")
    fig.tight_layout()
    for ext in ("svg", "png"):
        fig.savefig(out / f"fixed_probe.{ext}", dpi=150)


if __name__ == "__main__":
    sys.exit(main())
