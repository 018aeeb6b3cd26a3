#!/bin/bash
# Deposits with both protocols (static = the preset's new default, md = the scene with
# equilibrium.static_solve_quiet_tests = 0) and the linear response of each layer.
B=./granresp-new
set -e
for spec in "400 1" "400 2" "400 3" "400 4" "400 5" "1600 1" "1600 2"; do
  set -- $spec; n=$1; s=$2
  $B scene --preset paper-$n | sed 's/^static_solve_quiet_tests = 10 /static_solve_quiet_tests = 0 /' > md-$n.toml
  grep -q "^static_solve_quiet_tests = 0 " md-$n.toml
  for p in static md; do
    d=dep-$p-$n-$s
    [ -f $d/layer.ckpt ] || { if [ $p = static ]; then /usr/bin/time -f "%e s" $B deposit --preset paper-$n --seed $s --out $d --quiet; else /usr/bin/time -f "%e s" $B deposit --scene md-$n.toml --seed $s --out $d --quiet; fi; } 2> $d.time || true
    [ -f resp-$p-$n-$s/ensemble.csv ] || $B respond --layer $d/layer.ckpt --method linear --out resp-$p-$n-$s --no-figures > /dev/null
    echo "done $p $n $s"
  done
done
