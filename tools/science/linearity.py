#!/usr/bin/env python3
"""Linearity of the response in F0, per point and on the ensemble average (issue 15, item 1).

Reads a study folder made by `granresp study run` whose grid varies `response.f0` (in mean
grain weights) over the same layers (same sizes and seeds), e.g. docs/studies/linearity-400.toml,
and measures, at the bottom (z/h = 1) and at z/h = 0.5:

  * per point: for each overload point (layer seed, grain tag) present at every F0, the
    relative L2 difference of its profile h d(sigma_zz)/F0 from the same point's at the
    smallest F0, ||p_F - p_min|| / ||p_min||; the median over points and the fraction above
    the threshold;
  * on the ensemble: the same difference between the ensemble-averaged profiles (the mean
    over every point of every layer), the measure of the paper's Fig. 3.

The break point of each measure is the smallest F0 whose difference exceeds the threshold
(default 0.1). Writes <out>/linearity.csv and <out>/linearity.{svg,png} (difference against F0)
and <out>/ensemble_profiles.{svg,png} (the ensemble bottom profiles per unit F0, as Fig. 3).

Needs numpy and matplotlib (python3 -m venv V && V/bin/pip install numpy matplotlib).
Usage: tools/science/linearity.py STUDY_OUT [--out DIR] [--threshold 0.1]
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np


def read_tasks(study: Path):
    """{f0: {(seed, tag): {depth_over_h: {x_over_h: h dsigma_zz / F0}}}} and the sizes."""
    data: dict[float, dict] = defaultdict(dict)
    sizes = set()
    for task in sorted((study / "tasks").iterdir()):
        record = task / "task.json"
        points = task / "points.csv"
        if not record.exists() or not points.exists():
            continue
        rec = json.loads(record.read_text())
        if rec.get("status") != "done":
            continue
        f0 = float(rec["params"]["response.f0"])
        sizes.add(rec["n_grains"])
        rows = defaultdict(lambda: defaultdict(list))
        with points.open() as f:
            for r in csv.DictReader(f):
                key = (rec["seed"], int(r["tag"]))
                d = float(r["depth_over_h"])
                h = float(r["depth"]) / d
                rows[key][d].append((float(r["x_over_h"]), h * float(r["delta_sigma_zz"])))
        for key, depths in rows.items():
            data[f0][key] = {d: {round(x, 9): s / f0 for x, s in v} for d, v in depths.items()}
    return data, sizes


def on_grid(data, f0s, common, d):
    """Every profile at depth d on the x/h values they all share: {f0: {key: array}}, x."""
    xs = sorted(set.intersection(*(set(data[f][k][d]) for f in f0s for k in common)))
    return {f: {k: np.array([data[f][k][d][x] for x in xs]) for k in common} for f in f0s}, np.array(xs)


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", type=Path)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--threshold", type=float, default=0.1)
    a = ap.parse_args()
    out = a.out or a.study
    out.mkdir(parents=True, exist_ok=True)
    data, sizes = read_tasks(a.study)
    if len(data) < 2:
        print(f"{a.study}: fewer than two values of response.f0 done", file=sys.stderr)
        return 2
    f0s = sorted(data)
    base = f0s[0]
    common = set.intersection(*(set(data[f]) for f in f0s))
    depths = sorted({d for k in common for d in data[base][k]})
    rows = []
    grids = {d: on_grid(data, f0s, common, d) for d in depths}
    for d in depths:
        p, _ = grids[d]
        ens_base = np.mean([p[base][k] for k in common], axis=0)
        for f in f0s:
            per = [rel(p[f][k], p[base][k]) for k in common]
            ens = np.mean([p[f][k] for k in common], axis=0)
            rows.append(
                {
                    "depth_over_h": d,
                    "f0_weights": f,
                    "points": len(per),
                    "per_point_median": float(np.median(per)),
                    "per_point_mean": float(np.mean(per)),
                    "per_point_fraction_above": float(np.mean(np.array(per) > a.threshold)),
                    "ensemble": rel(ens, ens_base),
                }
            )
    with (out / "linearity.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    def breaks(col: str, d: float) -> str:
        over = [r["f0_weights"] for r in rows if r["depth_over_h"] == d and r[col] > a.threshold]
        return f"{min(over):g}" if over else f"> {f0s[-1]:g}"

    n = ",".join(str(s) for s in sorted(sizes))
    for d in depths:
        print(
            f"N = {n}, z/h = {d:g}, {len(common)} points, threshold {a.threshold:g}: "
            f"per point (median) breaks at F0 = {breaks('per_point_median', d)} weights, "
            f"ensemble at F0 = {breaks('ensemble', d)} weights"
        )
    for r in rows:
        print(
            f"  z/h {r['depth_over_h']:g}  F0 {r['f0_weights']:>5g}  per point median {r['per_point_median']:.3f}"
            f"  mean {r['per_point_mean']:.3f}  above {r['per_point_fraction_above']:.2f}  ensemble {r['ensemble']:.3f}"
        )
    plot(out, rows, depths, grids[max(depths)], common, f0s, a.threshold, n)
    return 0


def plot(out, rows, depths, bottom, common, f0s, threshold, n):
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for d in depths:
        r = [x for x in rows if x["depth_over_h"] == d and x["f0_weights"] != f0s[0]]
        f = [x["f0_weights"] for x in r]
        ax.plot(f, [x["per_point_median"] for x in r], "o-", label=f"per point (median), z/h = {d:g}")
        ax.plot(f, [x["ensemble"] for x in r], "s--", label=f"ensemble average, z/h = {d:g}")
    ax.axhline(threshold, color="grey", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(f0s[1:], [f"{f:g}" for f in f0s[1:]])
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.set_xlabel(r"$F_0$ / $\langle m\rangle g$")
    ax.set_ylabel(rf"$\|p_{{F_0}} - p_{{{f0s[0]:g}}}\| / \|p_{{{f0s[0]:g}}}\|$")
    ax.set_title(f"linearity of h $\\Delta\\sigma_{{zz}}/F_0$, N = {n}, {len(common)} points")
    ax.legend(fontsize=7)
    fig.tight_layout()
    for ext in ("svg", "png"):
        fig.savefig(out / f"linearity.{ext}", dpi=150)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    p, x = bottom
    for f in f0s:
        ax.plot(x, np.mean([p[f][k] for k in common], axis=0), label=f"$F_0$ = {f:g}")
    ax.set_xlabel("x / h")
    ax.set_ylabel(r"h $\Delta\sigma_{zz}$ / $F_0$ (bottom)")
    ax.set_title(f"ensemble bottom response, N = {n}, {len(common)} points (cf. paper Fig. 3)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    for ext in ("svg", "png"):
        fig.savefig(out / f"ensemble_profiles.{ext}", dpi=150)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
