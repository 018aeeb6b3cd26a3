#!/usr/bin/env python3
"""The collapse of the bottom response by h, checked on deeper layers (issue 15, item 4).

Reads ensemble tables (`ensemble.csv` of `granresp sweep`/`respond`, or a study's
`ensembles/<combination>-N<size>.csv`), each given as LABEL:PATH, and draws the bottom
response h d(sigma_zz)/F0 against x/h of every table, with its standard error as a band, in
one panel per method (`--md` tables on the left, `--linear` tables on the right). Prints each
curve's peak and full width at half maximum of the mean profile (linear interpolation at half
the peak; the errors are the studies' own jackknife errors, in their results tables).
Writes OUT.svg and OUT.png.

Needs matplotlib. Usage:
  tools/science/deep_collapse.py --md N=1600:S/N1600/ensemble.csv ... \
      --linear N=25600:D25/ensembles/max_fall_speed7-N25600.csv ... --out docs/figures/deep/collapse
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path


def bottom(path: Path):
    """(x/h, mean, stderr) of the bottom sigma_zz rows of an ensemble table, by x."""
    rows = [
        r
        for r in csv.DictReader(open(path))
        if r["component"] == "sigma_zz" and abs(float(r["depth_over_h"]) - 1.0) < 1e-9
    ]
    rows.sort(key=lambda r: float(r["x_over_h"]))
    err = [float(r["stderr"]) for r in rows]
    return [float(r["x_over_h"]) for r in rows], [float(r["mean"]) for r in rows], [e if e == e else 0.0 for e in err]


def peak_fwhm(xs, ys):
    """Peak and FWHM of a profile, half-maximum crossings interpolated linearly."""
    ip = max(range(len(ys)), key=lambda i: ys[i])
    half = 0.5 * ys[ip]

    def cross(indices, step):
        for i in indices:
            if ys[i] < half:
                j = i - step
                return xs[i] + (half - ys[i]) / (ys[j] - ys[i]) * (xs[j] - xs[i])
        return float("nan")

    return ys[ip], cross(range(ip + 1, len(ys)), 1) - cross(range(ip - 1, -1, -1), -1)


def parse(items):
    out = []
    for item in items or []:
        label, _, path = item.partition(":")
        out.append((label, Path(path)))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--md", nargs="*", help="LABEL:PATH of MD ensembles")
    ap.add_argument("--linear", nargs="*", help="LABEL:PATH of linear ensembles")
    ap.add_argument("--out", required=True, help="figure path without extension")
    a = ap.parse_args()
    panels = [("MD, F0 = 5 <m>g", parse(a.md)), ("linear response", parse(a.linear))]
    panels = [p for p in panels if p[1]]

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(panels), figsize=(6.2 * len(panels), 4.4), squeeze=False)
    for ax, (title, curves) in zip(axes[0], panels):
        for label, path in curves:
            xs, ys, es = bottom(path)
            p, w = peak_fwhm(xs, ys)
            print(f"{title:18} {label:10} peak {p:.3f}  FWHM/h {w:.3f}  ({path})")
            (line,) = ax.plot(xs, ys, lw=1.4, label=f"{label} (peak {p:.3f}, FWHM {w:.2f} h)")
            ax.fill_between(xs, [y - e for y, e in zip(ys, es)], [y + e for y, e in zip(ys, es)],
                            color=line.get_color(), alpha=0.2, lw=0)
        ax.set_xlim(-2.5, 2.5)
        ax.set_xlabel("x / h")
        ax.set_ylabel("h d sigma_zz / F0 at the bottom")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    for ext in ("svg", "png"):
        fig.savefig(out.with_suffix(f".{ext}"), dpi=130)
    print(f"wrote {out}.svg and {out}.png")


if __name__ == "__main__":
    main()
