#!/usr/bin/env python3
"""Mobilised friction of layers brought to rest by LAMMPS and by granresp from the same grid
(issue 15, item 1).

For each seed: the SPEC section 4 grid of a paper-N scene (drawn as tools/lammps/compare.py
draws it, from Python's random.Random(seed)) is exported once (`granresp export --scene
--grains --pair hooke`: data.lmp and in.granresp with granresp's law, time step, gravity and
fixed bottom), then
  - LAMMPS (`gran/hooke/history`) runs it until the kinetic energy per mobile grain is below
    the scene's criterion 5 (`equilibrium.kinetic_energy_tol` <m> g <D>, tested every 100
    steps), and dumps every contact's normal force and tangential force magnitude
    (`compute pair/local force p4`: the pair style's own f_n and |f_t| after its Coulomb cut);
  - granresp rests the same data file to its five deposition criteria (`granresp import
    --lammps-data`, which keeps the grid's velocities: a deposition from the same grid) and
    writes contacts.csv.
For both, the distribution of |f_t| / (mu f_n) over the contacts with f_n > 0: mean, the
fractions above 0.9 and 0.99, and the steps to rest. Writes <out>/mobilised-N.csv and
<out>/mobilised-N.{svg,png} (cumulative distributions).

Needs Debian's LAMMPS (`lmp`), numpy and matplotlib. Usage:
  tools/lammps/mobilised.py --size 400 --seeds 1,2,3 --granresp target/release/granresp --out DIR
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from compare import prepare_grid, read_toml, set_key, toml_float, write_grain_table  # noqa: E402

WRAPPER = """include in.granresp
compute forces all pair/local force p4
compute pairs all property/local patom1 patom2
dump contacts all local 1 contacts.dump c_pairs[1] c_pairs[2] c_forces[1] c_forces[2]
run 0
"""


def scene(gr: str, size: int, work: Path) -> tuple[Path, dict]:
    """The paper-N scene with its width written out (an exported grid needs one)."""
    text = subprocess.run([gr, "scene", "--preset", f"paper-{size}"], check=True, capture_output=True, text=True).stdout
    sc = read_toml(text)
    width = sc["layer"]["n_cols"] * 2.0 * sc["grains"]["r_max"]
    text = set_key(text, "layer", "width", toml_float(width))
    path = work / "scene.toml"
    path.write_text(text)
    return path, read_toml(text)


def lammps_rest(lmp: str, export: Path, run: Path, ke_tol: float, max_steps: int, mu: float) -> tuple[np.ndarray, int]:
    """LAMMPS from the exported grid to rest: mobilised friction of every loaded contact, and
    the step at which it stopped (max_steps if the kinetic energy never fell below ke_tol)."""
    run.mkdir(parents=True, exist_ok=True)
    for f in ("data.lmp", "in.granresp"):
        (run / f).write_bytes((export / f).read_bytes())
    (run / "rest.in").write_text(WRAPPER)
    subprocess.run(
        [lmp, "-in", "rest.in", "-var", "steps", str(max_steps), "-var", "thermo_every", "100",
         "-var", "rest_tol", repr(ke_tol), "-log", "log.lammps", "-screen", "none", "-nocite"],
        cwd=run, check=True,
    )
    log = (run / "log.lammps").read_text()
    halted = re.search(r"Fix halt condition for fix-id stop met on step (\d+)", log)
    steps = int(halted.group(1)) if halted else max_steps
    rows = [l.split() for l in (run / "contacts.dump").read_text().splitlines()[9:] if l.strip()]
    fn = np.array([float(r[2]) for r in rows])
    ft = np.array([float(r[3]) for r in rows])
    return ft[fn > 0] / (mu * fn[fn > 0]), steps


def granresp_rest(gr: str, export: Path, scene_path: Path, out: Path) -> tuple[np.ndarray, int]:
    """granresp from the same data file to its deposition criteria: mobilised friction of
    every loaded contact (contacts.csv), and the steps it took."""
    subprocess.run([gr, "import", "--lammps-data", str(export / "data.lmp"), "--scene", str(scene_path), "--out",
                    str(out), "--quiet"], check=True, capture_output=True)
    summary = json.loads((out / "summary.json").read_text())
    mu = summary["scene"]["contact"]["mu"]
    fn, ft = [], []
    with (out / "contacts.csv").open() as f:
        for r in csv.DictReader(f):
            fn.append(float(r["fn"]))
            ft.append(abs(float(r["ft"])))
    fn, ft = np.array(fn), np.array(ft)
    return ft[fn > 0] / (mu * fn[fn > 0]), int(summary["steps"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=400)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--granresp", default="target/release/granresp")
    ap.add_argument("--lmp", default="lmp")
    ap.add_argument("--max-steps", type=int, default=3_000_000)
    ap.add_argument("--work", type=Path, default=Path("mobilised-work"))
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    a.work.mkdir(parents=True, exist_ok=True)
    a.out.mkdir(parents=True, exist_ok=True)
    scene_path, sc = scene(a.granresp, a.size, a.work)
    mu = sc["contact"]["mu"]
    g, gr = sc["grains"], sc["gravity"]["g"]
    mean_m = g["density"] * np.pi * (g["r_min"] ** 2 + g["r_min"] * g["r_max"] + g["r_max"] ** 2) / 3.0
    ke_tol = sc["equilibrium"]["kinetic_energy_tol"] * mean_m * gr * (g["r_min"] + g["r_max"])
    groups: dict[str, list[np.ndarray]] = {"LAMMPS gran/hooke/history": [], "granresp": []}
    rows = []
    for seed in [int(s) for s in a.seeds.split(",")]:
        d = a.work / f"seed-{seed}"
        d.mkdir(exist_ok=True)
        write_grain_table(prepare_grid(sc, seed), d / "grains.csv")
        export = d / "export"
        subprocess.run([a.granresp, "export", "--scene", str(scene_path), "--grains", str(d / "grains.csv"), "--pair",
                        "hooke", "--out", str(export)], check=True, capture_output=True)
        lam, lam_steps = lammps_rest(a.lmp, export, d / "lammps", ke_tol, a.max_steps, mu)
        ours, our_steps = granresp_rest(a.granresp, export, scene_path, d / "granresp")
        for label, ratio, steps in (("LAMMPS gran/hooke/history", lam, lam_steps), ("granresp", ours, our_steps)):
            groups[label].append(ratio)
            rows.append({"code": label, "seed": seed, "contacts": len(ratio), "steps_to_rest": steps,
                         "mean": float(ratio.mean()), "above_0.9": float((ratio > 0.9).mean()),
                         "above_0.99": float((ratio > 0.99).mean())})
    for label, parts in groups.items():
        r = np.concatenate(parts)
        rows.append({"code": label, "seed": "all", "contacts": len(r),
                     "steps_to_rest": int(np.median([x["steps_to_rest"] for x in rows if x["code"] == label])),
                     "mean": float(r.mean()), "above_0.9": float((r > 0.9).mean()), "above_0.99": float((r > 0.99).mean())})
    with (a.out / f"mobilised-{a.size}.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print(f"{r['code']:<27} seed {r['seed']:>3}: {r['contacts']:>5} contacts, {r['steps_to_rest']:>8} steps, "
              f"mean {r['mean']:.3f}, > 0.9: {100 * r['above_0.9']:.2f}%, > 0.99: {100 * r['above_0.99']:.2f}%")
    plot(a.out, groups, a.size)
    return 0


def plot(out: Path, groups: dict, size: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for label, parts in groups.items():
        r = np.sort(np.concatenate(parts))
        ax.plot(r, 1.0 - np.arange(len(r)) / len(r), label=f"{label} ({len(r)} contacts)")
    ax.set_yscale("log")
    ax.set_xlabel(r"mobilised friction $|f_t| / (\mu f_n)$")
    ax.set_ylabel("fraction of contacts above")
    ax.set_title(f"paper-{size}, same grids, at rest")
    ax.legend(fontsize=8)
    fig.tight_layout()
    for ext in ("svg", "png"):
        fig.savefig(out / f"mobilised-{size}.{ext}", dpi=150)


if __name__ == "__main__":
    sys.exit(main())
