#!/usr/bin/env python3
"""Reads granresp's visualisation dumps back with the real tools' own readers and checks
them against the run's tables (tests/dumps.rs runs it; .ci/run installs the readers).

    python tools/dumps/check.py deposit L     # L/dump/ against L/grains.csv, L/contacts.csv
    python tools/dumps/check.py run R         # R/dump/ against R/final.csv
    python tools/dumps/check.py respond R     # R/dump/: dfn = fn - fn of the first frame

Readers: VTK's own `vtkXMLPolyDataReader` (PyPI `vtk`) for the .vtp files, the standard
library's XML parser for the .pvd index, and OVITO's `ovito.io.import_file` (PyPI `ovito`)
for the extended XYZ series. The final frame must equal the tables exactly (the files carry
round-trip floats), every frame listed in series.pvd must exist with both parts, the times
must increase and equal the run's simulated time (log.csv's, or energy.csv's, at the frame's
step; step * dt, dt from summary.json, where neither has the step). Prints one line per check and
exits 1 on the first failure.
"""

import csv
import json
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy
from ovito.io import import_file


def fail(msg):
    print(f"check.py: FAIL: {msg}")
    sys.exit(1)


def ok(msg):
    print(f"check.py: ok: {msg}")


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_vtp(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    if r.GetErrorCode() != 0:
        fail(f"{path}: VTK reader error {r.GetErrorCode()}")
    return r.GetOutput()


def arrays(data):
    return {data.GetArrayName(k): vtk_to_numpy(data.GetArray(k)) for k in range(data.GetNumberOfArrays())}


def series(dump):
    """(time, grains file, contacts file) of every step of series.pvd, in file order."""
    root = ET.parse(dump / "series.pvd").getroot()
    if root.get("type") != "Collection":
        fail("series.pvd is not a VTK Collection")
    steps = {}
    for ds in root.iter("DataSet"):
        steps.setdefault(float(ds.get("timestep")), {})[ds.get("part")] = ds.get("file")
    out = []
    for t, parts in steps.items():
        if set(parts) != {"0", "1"}:
            fail(f"series.pvd: time {t} has parts {sorted(parts)}, expected 0 (grains) and 1 (contacts)")
        out.append((t, dump / parts["0"], dump / parts["1"]))
    return out


def check_series(dump, dt, logged):
    """The series, its times increasing; a frame's time is the run's simulated time at its
    step: the time `logged` for that step (the log's, which counts a deposition's settling
    stage at its own step) where there is one, else step * dt."""
    s = series(dump)
    times = [t for t, _, _ in s]
    if times != sorted(times) or len(set(times)) != len(times):
        fail("series.pvd: times do not increase")
    matched = 0
    for t, g, c in s:
        if not g.is_file() or not c.is_file():
            fail(f"series.pvd lists {g.name} / {c.name}, missing")
        step = int(g.stem.split("-")[1])
        want = logged.get(step, step * dt)
        matched += step in logged
        if not math.isclose(t, want, rel_tol=1e-15, abs_tol=0.0):
            fail(f"series.pvd: {g.name} at time {t!r}, expected the run's time {want!r}")
    ok(f"series.pvd: {len(s)} frames, both parts each, times increasing, equal to the log's at "
       f"{matched} of them and to step * dt at the others")
    return s


def grains_of_vtp(path):
    poly = read_vtp(path)
    pts = vtk_to_numpy(poly.GetPoints().GetData())
    a = arrays(poly.GetPointData())
    return pts, a


def compare_grains(pts, a, table, where):
    n = len(table)
    if len(pts) != n:
        fail(f"{where}: {len(pts)} grains, table has {n}")
    col = lambda k, t=float: np.array([t(r[k]) for r in table])
    expect = {
        "tag": col("id", int), "x": col("x"), "y": col("y"), "radius": col("r"),
        "vx": col("vx"), "vy": col("vy"), "omega": col("omega"), "fixed": col("fixed", int),
    }
    got = {"tag": a["tag"], "x": pts[:, 0], "y": pts[:, 1], "radius": a["radius"], "vx": a["velocity"][:, 0],
           "vy": a["velocity"][:, 1], "omega": a["omega"], "fixed": a["fixed"]}
    for k, v in expect.items():
        if not np.array_equal(np.asarray(got[k], dtype=v.dtype), v):
            bad = int(np.argmax(np.asarray(got[k], dtype=v.dtype) != v))
            fail(f"{where}: {k} of grain row {bad}: {got[k][bad]!r}, table {v[bad]!r}")
    if np.any(pts[:, 2] != 0.0) or np.any(a["velocity"][:, 2] != 0.0):
        fail(f"{where}: z or v_z not 0")
    ok(f"{where}: {n} grains equal the table bit for bit (tag, x, y, radius, velocity, omega, fixed)")


def contacts_of_vtp(path):
    poly = read_vtp(path)
    a = arrays(poly.GetCellData())
    pts = vtk_to_numpy(poly.GetPoints().GetData()) if poly.GetNumberOfPoints() else np.zeros((0, 3))
    lines = poly.GetLines()
    conn = vtk_to_numpy(lines.GetConnectivityArray()) if poly.GetNumberOfLines() else np.zeros(0, int)
    return poly.GetNumberOfLines(), a, pts, conn


def check_contacts(path, table, grains, width):
    n, a, pts, conn = contacts_of_vtp(path)
    if n != len(table):
        fail(f"{path.name}: {n} lines, contacts.csv has {len(table)}")
    for k, t in (("i", int), ("j", int), ("fn", float), ("ft", float), ("sliding", int)):
        v = np.array([t(r[k]) for r in table])
        if not np.array_equal(np.asarray(a[k], dtype=v.dtype), v):
            fail(f"{path.name}: cell array {k} differs from contacts.csv")
    # Each line joins the two grain centres, j unwrapped next to i.
    xy = {int(g["id"]): (float(g["x"]), float(g["y"])) for g in grains}
    for k in range(n):
        p, q = pts[conn[2 * k]], pts[conn[2 * k + 1]]
        i, j = int(a["i"][k]), int(a["j"][k])
        if (p[0], p[1]) != xy[i] or q[1] != xy[j][1] or abs(q[0] - p[0]) > width / 2:
            fail(f"{path.name}: line {k} does not join grains {i} and {j}")
        if not math.isclose((q[0] - xy[j][0]) / width, round((q[0] - xy[j][0]) / width), abs_tol=1e-12):
            fail(f"{path.name}: line {k} ends at x = {q[0]}, not an image of grain {j}")
    counts = np.zeros(len(grains), int)
    for r in table:
        counts[int(r["i"])] += 1
        counts[int(r["j"])] += 1
    ok(f"{path.name}: {n} contact lines equal contacts.csv (i, j, fn, ft, sliding) and join the grain centres")
    return counts


def check_xyz(dump, table, width, counts, where):
    pipeline = import_file(str(dump / "grains-*.xyz"))
    frames = pipeline.num_frames
    data = pipeline.compute(frames - 1)
    p = data.particles
    if p.count != len(table):
        fail(f"OVITO {where}: {p.count} particles, table has {len(table)}")
    ids = np.asarray(p["Particle Identifier"])
    order = np.argsort(ids)
    col = lambda k, t=float: np.array([t(r[k]) for r in table])
    pos, vel = np.asarray(p["Position"])[order], np.asarray(p["Velocity"])[order]
    checks = {"id": (ids[order], col("id", int)), "x": (pos[:, 0], col("x")), "y": (pos[:, 1], col("y")),
              "r": (np.asarray(p["Radius"])[order], col("r")), "vx": (vel[:, 0], col("vx")),
              "vy": (vel[:, 1], col("vy")), "omega": (np.asarray(p["Angular Velocity"])[order][:, 2], col("omega")),
              "fixed": (np.asarray(p["fixed"])[order], col("fixed", int))}
    # OVITO's text parser is not correctly rounded (measured: 17 of 128 x off by one unit in
    # the last place); a real error is far larger than the 2 ulp allowed here.
    # Some OVITO properties are single precision (Radius): those must be within one float32
    # ulp of the value.
    worst = 0
    for k, (got, want) in checks.items():
        got = np.asarray(got)
        if got.dtype == np.float32:
            if np.any(np.abs(got.astype(np.float64) - want) > np.spacing(want.astype(np.float32))):
                fail(f"OVITO {where}: {k} (float32 in OVITO) differs from the table by more than a float32 ulp")
            continue
        got = got.astype(want.dtype)
        if want.dtype.kind == "f":
            ulps = np.abs(got - want) / np.spacing(np.abs(want))
            worst = max(worst, float(np.max(ulps)))
            if np.any(ulps > 2):
                fail(f"OVITO {where}: {k} differs from the table by {np.max(ulps):.0f} ulp")
        elif not np.array_equal(got, want):
            fail(f"OVITO {where}: {k} differs from the table")
    if np.any(np.asarray(p["Angular Velocity"])[:, :2] != 0.0) or np.any(pos[:, 2] != 0.0):
        fail(f"OVITO {where}: angular velocity not about z, or z != 0")
    if counts is not None and not np.array_equal(np.asarray(p["contacts"])[order], counts):
        fail(f"OVITO {where}: contacts per grain differ from contacts.csv")
    types = {t.id: t.name for t in p.particle_types.types}
    names = np.array([types[t] for t in np.asarray(p.particle_types)[order]])
    if not np.array_equal(names == "F", col("fixed", int) == 1):
        fail(f"OVITO {where}: particle types are not F for fixed, M for mobile")
    cell = np.asarray(data.cell)
    if not math.isclose(cell[0, 0], width, rel_tol=1e-15) or list(data.cell.pbc) != [True, False, False]:
        fail(f"OVITO {where}: cell {cell[0, 0]} x pbc {list(data.cell.pbc)}, expected width {width}, periodic x")
    ok(f"OVITO: {frames} frames; the last {where}: {p.count} grains equal the table (id, position, radius, "
       f"velocity, omega to {worst:.0f} ulp; fixed, type{', contacts' if counts is not None else ''} exactly); "
       f"cell width W, periodic x only")


def main():
    kind, out = sys.argv[1], Path(sys.argv[2])
    dump = out / "dump"
    summary = json.loads((out / "summary.json").read_text())
    if kind in ("deposit", "run"):
        dt = summary["dt"]
        width = summary["scene"]["layer"]["width"] or summary["scene"]["layer"]["n_cols"] * 2 * summary["scene"]["grains"]["r_max"]
        log = out / ("log.csv" if kind == "deposit" else "energy.csv")
        logged = {int(r["step"]): float(r["time"]) for r in read_csv(log)} if log.is_file() else {}
        s = check_series(dump, dt, logged)
        table = read_csv(out / ("grains.csv" if kind == "deposit" else "final.csv"))
        _, last_g, last_c = s[-1]
        pts, a = grains_of_vtp(last_g)
        compare_grains(pts, a, table, f"{last_g.name} (last frame)")
        counts = None
        if kind == "deposit":
            counts = check_contacts(last_c, read_csv(out / "contacts.csv"), table, width)
            if not np.array_equal(a["contacts"], counts):
                fail(f"{last_g.name}: contacts per grain differ from contacts.csv")
            ok(f"{last_g.name}: contacts per grain equal the counts of contacts.csv")
        check_xyz(dump, table, width, counts, "frame")
    elif kind == "respond":
        width = summary["width"]
        s = series(dump)
        first = contacts_of_vtp(s[0][2])[1]
        last = contacts_of_vtp(s[-1][2])[1]
        ref = {(int(i), int(j)): f for i, j, f in zip(first["i"], first["j"], first["fn"])}
        if np.any(first["dfn"] != 0.0):
            fail("respond: the first frame (the reference) has dfn != 0")
        for i, j, f, d in zip(last["i"], last["j"], last["fn"], last["dfn"]):
            key = (int(i), int(j))
            want = f - ref.get(key, ref.get((key[1], key[0]), 0.0))
            if d != want:
                fail(f"respond: contact {key}: dfn {d!r}, fn - fn_reference = {want!r}")
        # The loaded grain passes F0 on through a handful of contacts: one of them at least
        # changes by a good fraction of F0.
        top, f0 = float(np.max(np.abs(last["dfn"]))), summary["f0"]
        if top < 0.1 * f0:
            fail(f"respond: the largest |dfn| is {top:.4g}, below 0.1 F0 = {0.1 * f0:.4g}: no load in the dump")
        ok(f"respond: {len(s)} frames; dfn of the last frame's {len(last['fn'])} contacts = fn - fn of the "
           f"reference frame, 0 in the reference; the largest |dfn| = {top:.4g} (F0 = {f0:.4g})")
        pts, a = grains_of_vtp(s[-1][1])
        pipeline = import_file(str(dump / "grains-*.xyz"))
        p = pipeline.compute(pipeline.num_frames - 1).particles
        order = np.argsort(np.asarray(p["Particle Identifier"]))
        got, want = np.asarray(p["Position"])[order][:, :2], pts[:, :2]
        if np.any(np.abs(got - want) > 2 * np.spacing(np.abs(want))):
            fail("respond: OVITO's last frame positions differ from the last .vtp by more than 2 ulp")
        ok(f"respond: OVITO reads {pipeline.num_frames} frames; the last equals the last .vtp's positions (2 ulp)")
        steps = int(s[-1][1].stem.split("-")[1]) - int(s[0][1].stem.split("-")[1])
        if steps != summary["points"][0]["steps"]:
            fail(f"respond: the dumped run took {steps} steps, summary.json's first point {summary['points'][0]['steps']}")
        ok(f"respond: the dumped run is the first point's run: {steps} steps from the reference, as summary.json")
    else:
        fail(f"unknown kind {kind}")


if __name__ == "__main__":
    main()
