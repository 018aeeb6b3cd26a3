#!/usr/bin/env python3
"""Deposited-layer statistics of the two deposition protocols, seed by seed.

Reads DIR/dep-{static,md}-N-SEED/{summary.json,grains.csv,contacts.csv} and
DIR/resp-{static,md}-N-SEED/summary.json (a `granresp respond --method linear` of the layer),
as tools/settle/run.sh writes them, and prints per size and protocol the mean and the spread
(standard deviation over seeds) of: deposition steps, area fraction (mobile grain area over
W h), contacts per mobile grain, fraction of contacts with |f_t| >= 0.99 mu f_n, and the
bottom response's peak and FWHM/h; then, per quantity, the mean paired difference
static - md over the seeds against the seed spread.
Usage: python3 tools/settle/compare_protocols.py DIR
"""
import csv
import json
import math
import statistics
import sys
from collections import defaultdict
from pathlib import Path


def layer_stats(d):
    s = json.loads((d / "summary.json").read_text())
    mu = s["scene"]["contact"]["mu"]
    grains = list(csv.DictReader(open(d / "grains.csv")))
    mobile = {int(g["id"]) for g in grains if g["fixed"] == "0"}
    area = sum(math.pi * float(g["r"]) ** 2 for g in grains if int(g["id"]) in mobile)
    contacts = list(csv.DictReader(open(d / "contacts.csv")))
    per_grain = sum((int(c["i"]) in mobile) + (int(c["j"]) in mobile) for c in contacts) / len(mobile)
    near = sum(abs(float(c["ft"])) >= 0.99 * mu * float(c["fn"]) for c in contacts) / len(contacts)
    return {
        "steps": s["steps"],
        "area_fraction": area / (s["width"] * s["h"]),
        "contacts_per_grain": per_grain,
        "near_coulomb": near,
    }


def main(root):
    rows = defaultdict(dict)  # (n, seed) -> protocol -> stats
    for d in sorted(root.glob("dep-*-*-*")):
        if not d.is_dir() or not (d / "summary.json").exists():
            continue
        _, proto, n, seed = d.name.split("-")
        st = layer_stats(d)
        r = root / f"resp-{proto}-{n}-{seed}" / "summary.json"
        if r.exists():
            p = json.loads(r.read_text())["bottom_peak"]
            st["bottom_peak"], st["bottom_fwhm_over_h"] = p["peak"], p["fwhm_over_h"]
        rows[(int(n), int(seed))][proto] = st
    sizes = sorted({n for n, _ in rows})
    for n in sizes:
        seeds = [s for (m, s) in sorted(rows) if m == n and len(rows[(m, s)]) == 2]
        print(f"paper-{n}, seeds {seeds}")
        keys = [k for k in rows[(n, seeds[0])]["md"] if k in rows[(n, seeds[0])]["static"]]
        print(f"  {'quantity':22} {'static mean':>12} {'md mean':>12} {'seed spread':>12} {'mean diff':>12} {'diff/spread':>11}")
        for k in keys:
            a = [rows[(n, s)]["static"][k] for s in seeds]
            b = [rows[(n, s)]["md"][k] for s in seeds]
            spread = statistics.stdev(b) if len(b) > 1 else float("nan")
            diff = statistics.mean(x - y for x, y in zip(a, b))
            print(f"  {k:22} {statistics.mean(a):12.6g} {statistics.mean(b):12.6g} {spread:12.4g} {diff:12.4g} {(diff / spread if spread else float('nan')):11.3g}")
        for s in seeds:
            a, b = rows[(n, s)]["static"], rows[(n, s)]["md"]
            print(f"  seed {s}: steps {a['steps']} vs {b['steps']} ({b['steps'] / a['steps']:.2f}x); "
                  + ", ".join(f"{k} {a[k]:.6g}/{b[k]:.6g}" for k in keys if k != "steps"))


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "."))
