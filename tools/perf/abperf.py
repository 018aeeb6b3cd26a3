#!/usr/bin/env python3
"""CPU-time A/B of the step on a shared machine: `perf record -e cpu-clock` samples in the
step's code (World::in_phases and what it inlines) of `granresp bench --threads 1 --repeat 3
--steps STEPS`, binaries alternated round by round.

    python3 tools/perf/abperf.py SIZE STEPS ROUNDS BIN1 BIN2 ...

prints M particle-steps per CPU second per binary and round, and each binary's median ratio to
BIN1. The bench layers are read from /work/bench-layers (LAYERS env overrides)."""
import subprocess, sys, re, statistics, os
size, steps, rounds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
bins = sys.argv[4:]
F = 1999
pat = re.compile(r"in_phases|PhaseView|simd_pairs|scalar_pairs|integrate_rows|integrate_lanes|run_phase|Crew")
grains = {"1600": 1706, "6400": 6611, "25600": 4 * 6611, "102400": 16 * 6611}[size]
res = {b: [] for b in bins}
for k in range(rounds):
    order = bins if k % 2 == 0 else list(reversed(bins))
    for b in order:
        data = f"/tmp/abperf.{os.getpid()}.data"
        subprocess.run(["perf", "record", "-q", "-e", "cpu-clock", "-F", str(F), "-o", data, "--", b, "bench", "--sizes", size,
                        "--threads", "1", "--repeat", "3", "--steps", str(steps), "--layers", os.environ.get("LAYERS", "/work/bench-layers")],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        rep = subprocess.run(["perf", "report", "-i", data, "--stdio", "-n", "--sort", "sym"], capture_output=True, text=True).stdout
        n = 0
        for line in rep.splitlines():
            m = re.match(r"\s*[\d.]+%\s+(\d+)\s+\[.\]\s+(.*)", line)
            if m and pat.search(m.group(2)):
                n += int(m.group(1))
        cpu = n / F
        rate = grains * (3 * steps + 1) / cpu / 1e6
        res[b].append(rate)
        print(f"round {k} {os.path.basename(b)}: {n} samples, {rate:.1f} M particle-steps per CPU s", flush=True)
        os.remove(data)
base = bins[0]
for b in bins:
    r = [x / y for x, y in zip(res[b], res[base])]
    print(f"{os.path.basename(b)}: median {statistics.median(res[b]):.1f} M pst/CPU-s, ratio to {os.path.basename(base)} median {statistics.median(r):.3f} (range {min(r):.3f}-{max(r):.3f})")
