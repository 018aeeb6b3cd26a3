#!/usr/bin/env python3
"""How close the contacts of static layers are to sliding (issue 15, item 1).

For each layer folder given (a `granresp deposit` output: contacts.csv, summary.json), the
distribution of the mobilised friction |f_t| / (mu f_n) over its contacts with f_n > 0: the
fractions above 0.9 and 0.99, the fraction flagged sliding, the mean, and the steps the
deposition took. Folders may be grouped with LABEL=DIR1,DIR2,... (the fractions are then over
all contacts of the group). Writes <out>/coulomb.csv and <out>/coulomb.{svg,png} (cumulative
distributions, one curve per group).

Needs numpy and matplotlib. Usage: tools/science/coulomb.py LABEL=DIR[,DIR...] ... --out DIR
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np


def layer(dir_: Path):
    """Mobilised friction of every loaded contact, the sliding flags, and the deposition steps."""
    summary = json.loads((dir_ / "summary.json").read_text())
    mu = summary["scene"]["contact"]["mu"]
    ratio, sliding = [], []
    with (dir_ / "contacts.csv").open() as f:
        for r in csv.DictReader(f):
            fn, ft = float(r["fn"]), float(r["ft"])
            if fn > 0.0:
                ratio.append(abs(ft) / (mu * fn))
                sliding.append(r["sliding"] == "1")
    return np.array(ratio), np.array(sliding), summary.get("steps")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("groups", nargs="+", help="LABEL=DIR[,DIR...]")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    rows, curves = [], []
    for g in a.groups:
        label, _, dirs = g.partition("=")
        parts = [layer(Path(d)) for d in dirs.split(",")]
        ratio = np.concatenate([p[0] for p in parts])
        sliding = np.concatenate([p[1] for p in parts])
        steps = [p[2] for p in parts]
        rows.append(
            {
                "label": label,
                "layers": len(parts),
                "contacts": len(ratio),
                "above_0.9": float(np.mean(ratio > 0.9)),
                "above_0.99": float(np.mean(ratio > 0.99)),
                "sliding": float(np.mean(sliding)),
                "mean": float(np.mean(ratio)),
                "steps_mean": float(np.mean(steps)) if all(s is not None for s in steps) else float("nan"),
            }
        )
        curves.append((label, np.sort(ratio)))
    with (a.out / "coulomb.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print(
            f"{r['label']}: {r['layers']} layers, {r['contacts']} contacts, |ft|/(mu fn) > 0.9: {r['above_0.9']:.3f}, "
            f"> 0.99: {r['above_0.99']:.3f}, sliding {r['sliding']:.3f}, mean {r['mean']:.3f}, steps {r['steps_mean']:.0f}"
        )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for label, r in curves:
        ax.plot(r, 1.0 - np.arange(len(r)) / len(r), label=label)
    ax.set_yscale("log")
    ax.set_xlabel(r"$|f_t| / (\mu f_n)$")
    ax.set_ylabel("fraction of contacts above")
    ax.set_title("mobilised friction in static layers")
    ax.legend(fontsize=7)
    fig.tight_layout()
    for ext in ("svg", "png"):
        fig.savefig(a.out / f"coulomb.{ext}", dpi=150)
    return 0


if __name__ == "__main__":
    sys.exit(main())
