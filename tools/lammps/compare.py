#!/usr/bin/env python3
"""Side-by-side comparison of granresp with LAMMPS' granular package (issue 5, item 4).

One invocation writes the same scene for both codes (same grains, kn, kt, mu, damping, dt,
gravity, fixed bottom, periodic x, skin, number of steps), runs

  (1) LAMMPS on 1 core, (2) LAMMPS on 2 MPI ranks, (3) granresp on 1 thread,
  (4) granresp on 2 threads,

prints particle-steps per second of each and the ratios granresp / LAMMPS, and checks that both
describe the same physics (kinetic energy per grain after the same numbers of steps; optionally
the number of steps to rest). See tools/lammps/README.md for the matching choices.

Only the Python standard library is used. The one extra requirement beyond a checkout of the
repository is Debian's LAMMPS (`apt-get install -y lammps`: `lmp`, `mpirun`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import re
import shlex
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

try:
    import tomllib  # Python >= 3.11
except ModuleNotFoundError:  # pragma: no cover
    tomllib = None

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
SIZES = {100: 5, 400: 10, 1600: 20, 3600: 30, 6400: 40}


# --------------------------------------------------------------------------------------------
# small helpers


def say(*a):
    print(*a, flush=True)


def run_cmd(cmd, cwd=None, env=None, quiet=True):
    """Runs `cmd` (printed first, shell-quoted); returns its stdout. Fails loudly."""
    where = f"(cd {shlex.quote(str(cwd))} && " if cwd else ""
    say(f"  $ {where}{' '.join(shlex.quote(str(c)) for c in cmd)}{')' if cwd else ''}")
    t0 = time.time()
    p = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(p.stdout[-4000:] + "\n" + p.stderr[-4000:] + "\n")
        lg = Path(cwd or ".") / "log.lammps"
        if lg.is_file():
            sys.stderr.write("--- tail of " + str(lg) + " ---\n" + "".join(lg.read_text().splitlines(True)[-8:]))
        raise SystemExit(f"compare.py: command failed with status {p.returncode}: {cmd[0]}")
    if not quiet:
        sys.stdout.write(p.stdout)
    return p.stdout, time.time() - t0


def load_avg():
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def median(xs):
    return statistics.median(xs) if xs else float("nan")


# --------------------------------------------------------------------------------------------
# tools: granresp binary, lmp, mpirun


def find_granresp(args):
    if args.granresp:
        b = Path(args.granresp)
        if not b.is_file():
            raise SystemExit(f"compare.py: --granresp {b}: no such file")
        return b.resolve()
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    if not target.is_absolute():
        target = REPO / target
    b = target / "release" / "granresp"
    if not b.is_file() or args.build:
        say("granresp binary missing (or --build): building it")
        run_cmd(["cargo", "build", "--release"], cwd=REPO, quiet=True)
    if not b.is_file():
        raise SystemExit(f"compare.py: {b}: not found after cargo build --release")
    return b


def find_lammps(args):
    lmp = shutil.which(args.lmp) if os.path.sep not in args.lmp else args.lmp
    if not lmp:
        for alt in ("lmp", "lmp_serial", "lmp_mpi", "lmp_openmpi"):
            lmp = shutil.which(alt)
            if lmp:
                break
    if not lmp:
        raise SystemExit("compare.py: LAMMPS not found: install it with `apt-get install -y lammps` "
                         "(Debian's package provides `lmp`), or pass --lmp PATH")
    out = subprocess.run([lmp, "-h"], capture_output=True, text=True).stdout
    m = re.search(r"Large-scale Atomic/Molecular Massively Parallel Simulator - (.*)", out)
    version = m.group(1).strip() if m else "unknown version"
    mpirun = shutil.which(args.mpirun) if args.mpirun else None
    mpi_extra = []
    if mpirun:
        v = subprocess.run([mpirun, "--version"], capture_output=True, text=True)
        if "Open MPI" in (v.stdout + v.stderr) or "OpenRTE" in (v.stdout + v.stderr):
            if os.geteuid() == 0:
                mpi_extra.append("--allow-run-as-root")
    return lmp, version, out, mpirun, mpi_extra


# --------------------------------------------------------------------------------------------
# scene


def read_toml(text):
    if tomllib is None:
        raise SystemExit("compare.py: Python >= 3.11 is needed (tomllib)")
    return tomllib.loads(text)


def set_key(text, section, key, value):
    """Replaces `key = ...` inside `[section]` of a commented scene TOML, keeping the comment."""
    out, cur, done = [], None, False
    for line in text.splitlines():
        s = line.strip()
        m = re.match(r"^\[(.+)\]\s*(#.*)?$", s)
        if m:
            cur = m.group(1)
        elif cur == section and re.match(rf"^{re.escape(key)}\s*=", s):
            comment = line[line.index("#"):] if "#" in line else ""
            line = f"{key} = {value}".ljust(32) + comment
            done = True
        out.append(line)
    if not done:
        raise SystemExit(f"compare.py: scene has no key {section}.{key}")
    return "\n".join(out) + "\n"


def toml_float(x):
    r = repr(float(x))
    return r if ("." in r or "e" in r or "inf" in r or "nan" in r) else r + ".0"


def make_scene(gr, size, zeta, work):
    text, _ = run_cmd([gr, "scene", "--preset", f"paper-{size}"])
    sc = read_toml(text)
    rmax, ncols = sc["grains"]["r_max"], sc["layer"]["n_cols"]
    width = ncols * 2.0 * rmax  # as Scene::width(): n_cols as f64 * 2.0 * r_max
    text = set_key(text, "layer", "width", toml_float(width))
    text = set_key(text, "contact", "zeta", toml_float(zeta))
    text = set_key(text, "contact", "limit_damping", "true")
    path = work / "scene.toml"
    path.write_text(text)
    return path, read_toml(text)


def derived(sc):
    g, c = sc["grains"], sc["contact"]
    a, b, rho = g["r_min"], g["r_max"], g["density"]
    mean_m = rho * math.pi * (a * a + a * b + b * b) / 3.0
    mean_d = a + b
    # SPEC 3: dt = t_c/50 for the two lightest grains, stiffer of kn and 3 kt.
    m_eff_min = 0.5 * rho * math.pi * a * a
    k = max(c["kn"], 3.0 * c["kt"] if c["mu"] > 0 and c["kt"] > 0 else 0.0)
    dt = math.pi * math.sqrt(m_eff_min / k) / sc["numerics"]["steps_per_contact"]
    return dict(mean_m=mean_m, mean_d=mean_d, dt_spec=dt, unit=mean_m * sc["gravity"]["g"] * mean_d)


# --------------------------------------------------------------------------------------------
# initial grains


def prepare_grid(sc, seed):
    """SPEC section 4, as protocol::prepare does it, but drawn from Python's random.Random(seed):
    bottom line first (side by side, equal gaps), then the grid of mobile grains, row by row."""
    rng = random.Random(seed)
    g, lay = sc["grains"], sc["layer"]
    rmin, rmax = g["r_min"], g["r_max"]
    w = lay["n_cols"] * 2.0 * rmax
    radius = lambda: rmin + (rmax - rmin) * rng.random()
    bottom, used = [], 0.0
    while True:
        r = radius()
        if used + 2.0 * r > w and len(bottom) >= 2:
            break
        used += 2.0 * r
        bottom.append(r)
    gap = max((w - used) / len(bottom), 0.0)
    n = lay["n_rows"] * lay["n_cols"]
    spacing = 2.0 * rmax
    mobile_r = [radius() for _ in range(n)]
    v0 = lay["v0"]
    recs = []
    for k, r in enumerate(mobile_r):
        row, col = divmod(k, lay["n_cols"])
        vx = v0 * (2.0 * rng.random() - 1.0)
        vy = v0 * (2.0 * rng.random() - 1.0)
        recs.append((k, math.fmod((col + 0.5) * spacing, w), (row + 1.0) * spacing, r, vx, vy, 0.0, 0))
    x = 0.0
    for b, r in enumerate(bottom):
        x = r if b == 0 else x + bottom[b - 1] + gap + r
        recs.append((n + b, x, 0.0, r, 0.0, 0.0, 0.0, 1))
    return recs


def read_grain_table(path):
    lines = Path(path).read_text().splitlines()
    head = lines[0].split(",")
    assert head[:8] == ["id", "x", "y", "r", "vx", "vy", "omega", "fixed"], path
    recs = []
    for l in lines[1:]:
        if not l.strip():
            continue
        f = l.split(",")
        recs.append((int(f[0]), float(f[1]), float(f[2]), float(f[3]), float(f[4]), float(f[5]),
                     float(f[6]), int(f[7])))
    recs.sort()
    return recs


def write_grain_table(recs, path):
    with open(path, "w") as f:
        f.write("id,x,y,r,vx,vy,omega,fixed\n")
        for (i, x, y, r, vx, vy, w, fx) in recs:
            f.write(f"{i},{x!r},{y!r},{r!r},{vx!r},{vy!r},{w!r},{fx}\n")


def export_style(gr, style, work):
    """`granresp export` of the scene and grains for LAMMPS pair style `style` (hooke or
    granular) into work/export-STYLE: data.lmp and in.granresp, the translation of the
    scene that the library owns (src/io/lammps.rs). Returns (directory, the pair lines, None)
    or (None, None, the reason) when the style cannot reproduce the scene."""
    d = work / f"export-{style}"
    cmd = [gr, "export", "--scene", work / "scene.toml", "--grains", work / "grains.csv", "--pair", style,
           "--out", d]
    say(f"  $ {' '.join(shlex.quote(str(c)) for c in cmd)}")
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if p.returncode == 2:
        return None, None, p.stderr.strip().removeprefix("granresp: error: ")
    if p.returncode != 0:
        raise SystemExit(f"compare.py: granresp export failed: {p.stderr.strip()}")
    pair = [l for l in (d / "in.granresp").read_text().splitlines() if l.startswith("pair_")]
    return d, pair, None


# --------------------------------------------------------------------------------------------
# runs


def parse_lammps_log(path):
    text = Path(path).read_text()
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
    if not m:
        raise SystemExit(f"compare.py: {path}: no 'Loop time' line (LAMMPS failed?)")
    loop, procs, steps, atoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
    series, on = {}, False
    for line in text.splitlines():
        if line.startswith("Step ") and "c_ke" in line:
            on = True
            continue
        if on:
            if line.startswith("Loop time"):
                on = False
                continue
            f = line.split()
            if len(f) == 4 and f[0].isdigit():
                series[int(f[0])] = float(f[1]) + float(f[2])
    c = re.search(r"([0-9.]+)% CPU use with", text)
    return dict(loop_s=loop, procs=procs, steps=steps, atoms=atoms, cpu_pct=float(c.group(1)) if c else float("nan"),
                psps=atoms * steps / loop if loop > 0 else float("nan"), ke=series)


def run_lammps(ctx, style, np_, steps, tag, rest=None):
    d = ctx["work"] / f"lammps-{style}-np{np_}-{tag}"
    d.mkdir(parents=True, exist_ok=True)
    for f in ("data.lmp", "in.granresp"):
        shutil.copy(ctx["exports"][style] / f, d / f)
    cmd = [ctx["lmp"], "-in", "in.granresp", "-var", "steps", str(steps), "-var", "thermo_every",
           str(ctx["thermo_every"]), "-log", "log.lammps", "-screen", "none", "-nocite"]
    if rest is not None:
        cmd += ["-var", "rest_tol", repr(rest)]
    if np_ > 1:
        if not ctx["mpirun"]:
            raise SystemExit("compare.py: mpirun not found (Debian's lammps package pulls in OpenMPI)")
        cmd = [ctx["mpirun"], *ctx["mpi_extra"], "-np", str(np_), *cmd]
    run_cmd(cmd, cwd=d)
    r = parse_lammps_log(d / "log.lammps")
    r["dir"] = d
    return r


def read_energy(path):
    lines = Path(path).read_text().splitlines()
    assert lines[0] == "step,time,kinetic,elastic,potential", path
    return {int(l.split(",")[0]): float(l.split(",")[2]) for l in lines[1:] if l.strip()}


def perturbed(recs, amp, seed):
    rng = random.Random(seed)
    out = []
    for (i, x, y, r, vx, vy, w, fx) in recs:
        if not fx:
            vx += amp * (2.0 * rng.random() - 1.0)
            vy += amp * (2.0 * rng.random() - 1.0)
        out.append((i, x, y, r, vx, vy, w, fx))
    return out


def run_granresp(ctx, threads, steps, tag, energy_every=None, grains=None):
    d = ctx["work"] / f"granresp-t{threads}-{tag}"
    cmd = [ctx["granresp"], "run", "--scene", ctx["work"] / "scene.toml",
           "--grains", grains or ctx["work"] / "grains.csv", "--steps", str(steps), "--out", d,
           "--energy-every", str(energy_every or ctx["thermo_every"]), "--threads", str(threads)]
    run_cmd(cmd)
    s = json.loads((d / "summary.json").read_text())
    cpu_pct = 100.0 * s.get("cpu_s", float("nan")) / (s["wall_s"] * threads) if s["wall_s"] > 0 else float("nan")
    return dict(psps=s["particle_steps_per_s"], wall_s=s["wall_s"], dt=s["dt"], steps=s["steps"], cpu_pct=cpu_pct,
                n=s.get("n_grains"), ke=read_energy(d / "energy.csv"), dir=d, summary=s)


# --------------------------------------------------------------------------------------------
# LAMMPS self-checks (units and conventions this comparison relies on)


SELFCHECK = """units lj
dimension 2
atom_modify map array
atom_style sphere
boundary p f p
region b block 0 200 -2 5 -0.5 0.5
create_box 1 b
create_atoms 1 single 10 0.5 0
set atom 1 diameter 1.0
set atom 1 density/disc 1.0
comm_modify vel yes
pair_style gran/hooke/history 1000 750 40 0 0.5 0 limit_damping
pair_coeff * *
fix g all gravity 1.0 vector 0 -1 0
fix w all wall/gran hooke/history 1000 750 40 0 0.5 0 yplane 0 NULL
fix int all nve/sphere disc
fix e2 all enforce2d
set atom 1 omega 0 0 -10
run 20000
print "CHECK ratio $(vx[1]/(10*0.5):%.6f)"
print "CHECK mass $(mass[1]:%.12f)"
"""


def selfcheck(ctx):
    """A disk spun at w0 and set down on a flat wall rolls at w0 r I/(I + m r^2): 1/3 for a disk
    (I = m r^2/2, `nve/sphere disc`), 2/7 for a sphere. And `set density/disc` gives m = rho pi r^2."""
    d = ctx["work"] / "lammps-selfcheck"
    d.mkdir(parents=True, exist_ok=True)
    (d / "in.lmp").write_text(SELFCHECK)
    run_cmd([ctx["lmp"], "-in", "in.lmp", "-log", "log.lammps", "-screen", "none", "-nocite"], cwd=d)
    t = (d / "log.lammps").read_text()
    ratio = float(re.search(r"^CHECK ratio (\S+)", t, re.M).group(1))
    mass = float(re.search(r"^CHECK mass (\S+)", t, re.M).group(1))
    ok_r = abs(ratio - 1 / 3) < 2e-3
    ok_m = abs(mass - math.pi * 0.25) < 1e-10
    say(f"  LAMMPS self-check: rolling disk v/(w0 r) = {ratio:.4f} (disk 1/3, sphere 2/7 = 0.2857) "
        f"{'ok' if ok_r else 'FAILED'}; mass of r = 0.5 = {mass:.10f} (pi r^2 = {math.pi / 4:.10f}) "
        f"{'ok' if ok_m else 'FAILED'}")
    if not (ok_r and ok_m):
        raise SystemExit("compare.py: LAMMPS self-check failed: disk inertia or 2D mass convention differ")


# --------------------------------------------------------------------------------------------
# main


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=1600, choices=sorted(SIZES),
                    help="paper-N scene (N mobile grains); the issue's sizes are 1600 and 6400")
    ap.add_argument("--steps", type=int, default=20000, help="steps of every timed run (default 20000)")
    ap.add_argument("--dense", action="store_true",
                    help="start from a granresp-deposited static layer (granresp deposit --preset "
                         "paper-N) instead of the prepared grid (the early fall)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the grid / of the deposited layer")
    ap.add_argument("--zeta", type=float, default=0.5,
                    help="normal damping ratio of the comparison scene, both codes (default 0.5; "
                         "pair granular's Tsuji form reaches zeta <= 0.636 only)")
    ap.add_argument("--pair", choices=["hooke", "granular", "both"], default="both",
                    help="LAMMPS pair style: gran/hooke/history (the speed reference), granular "
                         "(hooke + damping tsuji, exact per-pair damping), or both (default)")
    ap.add_argument("--np", type=int, default=2, help="MPI ranks / threads of the parallel runs")
    ap.add_argument("--repeat", type=int, default=1, help="repeat every timed run, report medians")
    ap.add_argument("--ke-every", type=int, default=1000, help="energy sampling interval (steps)")
    ap.add_argument("--ke-until", type=int, default=10000, help="last step of the KE check window")
    ap.add_argument("--margin", type=float, default=0.03,
                    help="allowed |KE_lammps - KE_granresp| / (largest KE_granresp so far) at every "
                         "sample of the window (default 0.03; see README)")
    ap.add_argument("--rest", action="store_true",
                    help="also run both codes until the kinetic energy per grain is below "
                         "--rest-tol <m> g <D> and compare the step counts")
    ap.add_argument("--rest-tol", type=float, default=1e-8)
    ap.add_argument("--rest-max-steps", type=int, default=2_000_000)
    ap.add_argument("--work", default=None,
                    help="work root (default target/lammps-compare); the runs go to "
                         "ROOT/paper-N-PHASE, a deposited layer to ROOT/deposit-paper-N-seedS")
    ap.add_argument("--layer", default=None,
                    help="--dense: an existing deposit directory (or its grains.csv) to use")
    ap.add_argument("--granresp", default=None, help="granresp binary (default: target/release, built if missing)")
    ap.add_argument("--build", action="store_true", help="run cargo build --release first")
    ap.add_argument("--lmp", default="lmp", help="LAMMPS binary (default lmp)")
    ap.add_argument("--mpirun", default="mpirun")
    ap.add_argument("--json", default=None, help="also write the results as JSON here")
    args = ap.parse_args()
    if args.steps < args.ke_every or args.ke_until < args.ke_every:
        ap.error("--steps and --ke-until must be at least --ke-every (the first energy sample)")

    phase = "dense" if args.dense else "early"
    root = (Path(args.work) if args.work else REPO / "target" / "lammps-compare").resolve()
    work = root / f"paper-{args.size}-{phase}"
    work.mkdir(parents=True, exist_ok=True)
    say(f"== granresp vs LAMMPS: paper-{args.size}, {phase} phase, {args.steps} steps, work dir {work}")
    say(f"   machine: {os.cpu_count()} CPUs, {cpu_model()}; load average {load_avg():.2f}")

    gr = find_granresp(args)
    lmp, lver, lhelp, mpirun, mpi_extra = find_lammps(args)
    say(f"   granresp: {gr}")
    say(f"   LAMMPS: {lmp} ({lver}); mpirun: {mpirun or 'not found'}")
    styles = ["hooke", "granular"] if args.pair == "both" else [args.pair]
    for s, name in (("hooke", "gran/hooke/history"), ("granular", "granular")):
        if s in styles and not re.search(rf"(^|\s){re.escape(name)}(\s|$)", lhelp):
            raise SystemExit(f"compare.py: this LAMMPS has no pair style {name} (GRANULAR package)")

    # scene
    scene_path, sc = make_scene(gr, args.size, args.zeta, work)
    d = derived(sc)
    g = sc["grains"]
    ctx = dict(work=work, scene=sc, d=d, granresp=gr, lmp=lmp, mpirun=mpirun, mpi_extra=mpi_extra,
               thermo_every=args.ke_every)

    say("-- LAMMPS conventions")
    selfcheck(ctx)

    # initial grains
    say("-- initial grains")
    if args.dense:
        dep = root / f"deposit-paper-{args.size}-seed{args.seed}"
        if args.layer:
            dep = Path(args.layer)
            dep = dep.parent if dep.is_file() else dep
        if not (dep / "grains.csv").is_file():
            run_cmd([gr, "deposit", "--preset", f"paper-{args.size}", "--seed", str(args.seed),
                     "--out", dep, "--quiet"])
        else:
            say(f"  reusing the deposited layer {dep}/grains.csv")
        recs = read_grain_table(dep / "grains.csv")
        say(f"  dense: the static layer deposited by granresp (paper preset, seed {args.seed}); tangential "
            f"histories start at zero in both codes (a grain table carries none)")
    else:
        recs = prepare_grid(sc, args.seed)
        say(f"  early: SPEC 4 grid drawn with Python random.Random({args.seed}) (same scene, not "
            f"granresp's ChaCha stream)")
    n_mob = sum(1 for r in recs if not r[7])
    n_fix = len(recs) - n_mob
    write_grain_table(recs, work / "grains.csv")
    say(f"  {n_mob} mobile + {n_fix} fixed grains -> {work}/grains.csv")

    # physics mapping: granresp export writes the data file and the input script
    say("-- the scene in LAMMPS (granresp export)")
    notes, exports = {}, {}
    for s in list(styles):
        dx, pair, why = export_style(gr, s, work)
        if dx is None:
            notes[s] = f"skipped: {why}"
            say(f"  {s}: {notes[s]}")
            styles.remove(s)
            continue
        exports[s] = dx
        notes[s] = "; ".join(pair)
        for c in pair:
            say(f"      {c}")
    ctx["exports"] = exports

    # runs: granresp first (its summary gives the dt LAMMPS must use)
    say("-- runs")
    results = {}
    load_before = load_avg()
    dt = None
    for rep in range(args.repeat):
        for th in (1, args.np):
            r = run_granresp(ctx, th, args.steps, f"r{rep}")
            if dt is None:
                dt = r["dt"]
                ctx["dt"] = dt
                if abs(dt - d["dt_spec"]) > 1e-12 * dt:
                    say(f"  note: granresp dt {dt!r} differs from SPEC 3's t_c/50 = {d['dt_spec']!r}")
                say(f"  dt = {dt!r} (granresp summary.json; SPEC 3 t_c/50 = {d['dt_spec']!r})")
                for st, dx in exports.items():
                    ts = re.search(r"^timestep (\S+)$", (dx / "in.granresp").read_text(), re.M)
                    if not ts or float(ts.group(1)) != dt:
                        raise SystemExit(f"compare.py: {dx}/in.granresp: timestep {ts and ts.group(1)} != granresp's dt {dt!r}")
            results.setdefault(("granresp", th), []).append(r)
        for s in styles:
            for np_ in (1, args.np):
                r = run_lammps(ctx, s, np_, args.steps, f"r{rep}")
                results.setdefault((s, np_), []).append(r)
    load_after = load_avg()

    # table
    say("")
    say(f"== particle-steps per second, paper-{args.size} {phase}, {args.steps} steps, "
        f"{n_mob + n_fix} grains (mobile + fixed), median of {args.repeat}")
    say(f"   load average before {load_before:.2f}, after {load_after:.2f} ({os.cpu_count()} CPUs); a CPU "
        f"use well below 100% means other processes took the cores (the figures are then low)")
    names = {"granresp": "granresp run", "hooke": "LAMMPS gran/hooke/history", "granular": "LAMMPS granular (tsuji)"}
    rows = []
    for (code, p), rs in results.items():
        ps = [r["psps"] for r in rs]
        unit = "thread" if code == "granresp" else "MPI rank"
        rows.append((code, p, median(ps), min(ps), max(ps)))
        cpu = median([r["cpu_pct"] for r in rs])
        say(f"   {names[code] + f', {p} {unit}' + ('s' if p > 1 else ''):44s} {median(ps):12.4e}"
            f"   (min {min(ps):.3e}, max {max(ps):.3e}; CPU use {cpu:5.1f}% per {unit})")
    med = {(c, p): m for (c, p, m, _, _) in rows}
    say("   ratios granresp / LAMMPS:")
    for s in styles:
        say(f"     vs {names[s]:28s} 1 thread / 1 core: {med[('granresp', 1)] / med[(s, 1)]:6.2f}x   "
            f"{args.np} threads / {args.np} ranks: {med[('granresp', args.np)] / med[(s, args.np)]:6.2f}x")
    say(f"   granresp {args.np} threads / 1 thread: {med[('granresp', args.np)] / med[('granresp', 1)]:.2f}x;  "
        + ";  ".join(f"LAMMPS {s} {args.np} ranks / 1: {med[(s, args.np)] / med[(s, 1)]:.2f}x" for s in styles))

    # physics check: KE per mobile grain
    say("")
    unit = d["unit"]
    g1 = results[("granresp", 1)][0]["ke"]
    g2 = results[("granresp", args.np)][0]["ke"]
    same_threads = all(g1[k] == g2.get(k) for k in g1)
    window = [k for k in sorted(g1) if 0 < k <= args.ke_until]
    if not window:
        raise SystemExit(f"compare.py: no energy sample in steps 1..{args.ke_until}: use --steps >= --ke-every")
    margin = args.margin
    # control: granresp again, every mobile velocity component perturbed by up to 1e-3 v0:
    # the same physics in another microstate, i.e. the chaotic spread of the aggregate KE.
    say("-- control run (granresp, velocities perturbed by up to 1e-3 v0)")
    ctrl_recs = perturbed(recs, 1e-3 * sc["layer"]["v0"], args.seed + 1000)
    write_grain_table(ctrl_recs, work / "grains-control.csv")
    ctrl = run_granresp(ctx, args.np, max(window), "control", grains=work / "grains-control.csv")["ke"]

    def dev(other):
        """per step: (other - granresp)/granresp, and |other - granresp| / max_{j<=k} granresp(j)"""
        out, peak = {}, 0.0
        for k in window:
            peak = max(peak, g1[k])
            o = other.get(k, float("nan"))
            out[k] = ((o - g1[k]) / g1[k], abs(o - g1[k]) / peak)
        return out

    devs = {s: dev(results[(s, 1)][0]["ke"]) for s in styles}
    devs["control"] = dev(ctrl)
    say(f"== kinetic energy (translation + rotation) per mobile grain, units <m> g <D> = {unit:.6g}")
    cols = styles + ["control"]
    say("   step   granresp     " + "".join(f"{c[:8] + ' KE':>13s} {'rel':>9s} {'rel/peak':>8s} " for c in cols))
    for k in window:
        line = f"   {k:6d} {g1[k] / n_mob / unit:12.5e} "
        for c in cols:
            o = results[(c, 1)][0]["ke"].get(k) if c != "control" else ctrl.get(k)
            r, rp = devs[c][k]
            line += f"{o / n_mob / unit:13.5e} {r:+9.2e} {rp:8.2e} "
        say(line)
    say("   rel = (KE_other - KE_granresp)/KE_granresp;  rel/peak = |KE_other - KE_granresp| / (largest "
        "KE_granresp so far): the difference as a fraction of the kinetic energy released")
    say(f"   granresp 1 and {args.np} threads: {'bit-identical energies' if same_threads else 'ENERGIES DIFFER'}")
    worst = {c: max(v[1] for v in devs[c].values()) for c in cols}
    worst_rel = {c: max(abs(v[0]) for v in devs[c].values()) for c in cols}
    mpi = {}
    for s in styles:
        l1, lp = results[(s, 1)][0]["ke"], results[(s, args.np)][0]["ke"]
        mpi[s] = max(abs(lp[k] - l1[k]) / l1[k] for k in window)
    say(f"   control (same physics, another microstate): max rel/peak {worst['control']:.4f}, max |rel| "
        f"{worst_rel['control']:.4f}")
    verdict = {}
    for s in styles:
        ok = worst[s] <= margin
        verdict[s] = ok
        say(f"   {names[s]}: max rel/peak over steps {window[0]}..{window[-1]} = {worst[s]:.4f} (margin "
            f"{margin}) {'PASS' if ok else 'FAIL'};  max |rel| {worst_rel[s]:.4f};  LAMMPS np1 vs np{args.np} "
            f"max |rel| {mpi[s]:.1e}")
    rest = None
    if args.rest:
        rest = rest_check(ctx, args, styles, n_mob, unit)

    if args.json:
        out = dict(size=args.size, phase=phase, steps=args.steps, repeat=args.repeat,
                   n_grains=n_mob + n_fix, n_mobile=n_mob, dt=dt, zeta=args.zeta,
                   load_before=load_before, load_after=load_after,
                   psps={f"{c}-{p}": [r["psps"] for r in rs] for (c, p), rs in results.items()},
                   median={f"{c}-{p}": m for (c, p), m in med.items()},
                   ke_per_grain={f"{c}-{p}": {k: v / n_mob / unit for k, v in rs[0]["ke"].items()}
                                 for (c, p), rs in results.items()},
                   ke_max_rel_peak=worst, ke_max_rel=worst_rel, ke_mpi_max_rel=mpi, margin=margin,
                   passed=verdict,
                   threads_identical=same_threads, notes=notes, rest=rest)
        Path(args.json).write_text(json.dumps(out, indent=1, default=str))
        say(f"   wrote {args.json}")
    if not all(verdict.values()) or not same_threads:
        sys.exit(1)


def first_below(series, n_mob, thr):
    for k in sorted(series):
        if k > 0 and series[k] / n_mob < thr:
            return k
    return None


def rest_check(ctx, args, styles, n_mob, unit):
    thr = args.rest_tol * unit
    say("")
    say(f"== steps to rest: KE per mobile grain < {args.rest_tol} <m> g <D>, tested every 100 steps")
    out = {}
    ctx_rest = dict(ctx, thermo_every=100)
    lam = {}
    for s in styles:
        for np_ in (1, args.np):
            r = run_lammps(ctx_rest, s, np_, args.rest_max_steps, "rest", rest=thr)
            k = first_below(r["ke"], n_mob, thr)
            lam[(s, np_)] = k
            say(f"   LAMMPS {s} np{np_}: {k if k else 'not within ' + str(args.rest_max_steps)} steps")
    longest = max([k for k in lam.values() if k] or [args.rest_max_steps // 2])
    steps = min(args.rest_max_steps, int(math.ceil(2.0 * longest / 100.0)) * 100)
    r = run_granresp(ctx, args.np, steps, "rest", energy_every=100)
    kg = first_below(r["ke"], n_mob, thr)
    say(f"   granresp: {kg if kg else 'not within ' + str(steps)} steps")
    for (s, np_), k in lam.items():
        if k and kg:
            say(f"   LAMMPS {s} np{np_} / granresp = {k / kg:.2f}")
    out = dict(granresp=kg, **{f"{s}-np{p}": k for (s, p), k in lam.items()})
    return out


def cpu_model():
    try:
        for l in open("/proc/cpuinfo"):
            if l.startswith("model name"):
                return l.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


if __name__ == "__main__":
    main()
