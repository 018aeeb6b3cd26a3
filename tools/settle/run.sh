#!/bin/bash
# Deposits paper-N layers with both deposition protocols and the linear response of each, into
# the current directory, for tools/settle/compare_protocols.py:
#   static: the preset (the default, equilibrium.static_solve_quiet_tests = 10)
#   md:     the preset's scene with equilibrium.static_solve_quiet_tests = 0 (MD to rest)
# Usage: B=path/to/granresp tools/settle/run.sh "400 1" "400 2" ... "1600 1" (size, seed pairs)
set -e
B=${B:-granresp}
for spec in "$@"; do
  set -- $spec; n=$1; s=$2
  $B scene --preset paper-$n | sed 's/^static_solve_quiet_tests = 10 /static_solve_quiet_tests = 0 /' > md-$n.toml
  grep -q "^static_solve_quiet_tests = 0 " md-$n.toml
  for p in static md; do
    d=dep-$p-$n-$s
    if [ ! -f $d/layer.ckpt ]; then
      if [ $p = static ]; then src="--preset paper-$n"; else src="--scene md-$n.toml"; fi
      /usr/bin/time -f "%e s wall" $B deposit $src --seed $s --out $d --quiet 2> $d.time
    fi
    [ -f resp-$p-$n-$s/summary.json ] || $B respond --layer $d/layer.ckpt --method linear --out resp-$p-$n-$s --no-figures --threads 1 > /dev/null
    echo "done $p $n $s"
  done
done
