#!/bin/bash
# Deposits paper-N layers with both deposition protocols and the linear response of each, into
# the current directory, for tools/settle/compare_protocols.py:
#   static: the preset (the default: settling at 4 dt once the kinetic energy per grain is
#           below 1e-2, equilibrium.settle_time_step_factor = 4, then the static finish,
#           equilibrium.static_solve_quiet_tests = 10); with STATIC_FACTOR=1 the static
#           finish at dt throughout (the protocol of sessions 6-8)
#   md:     the preset's scene with equilibrium.static_solve_quiet_tests = 0 and
#           equilibrium.settle_time_step_factor = 1 (MD to rest at dt, the paper's protocol)
# Only the [equilibrium] section is edited: the responses keep their own protocol.
# Usage: B=path/to/granresp tools/settle/run.sh "400 1" "400 2" ... "1600 1" (size, seed pairs)
set -e
B=${B:-granresp}
for spec in "$@"; do
  set -- $spec; n=$1; s=$2
  eq='/^\[equilibrium\]/,/^\[overload\]/'
  $B scene --preset paper-$n |
    sed "$eq s/^static_solve_quiet_tests = 10 /static_solve_quiet_tests = 0  /; $eq s/^settle_time_step_factor = 4.0 /settle_time_step_factor = 1.0 /" > md-$n.toml
  $B scene --preset paper-$n |
    sed "$eq s/^settle_time_step_factor = 4.0 /settle_time_step_factor = ${STATIC_FACTOR:-4}.0 /" > static-$n.toml
  if [ "$(grep -c '^static_solve_quiet_tests = 0 ' md-$n.toml)" != 1 ] || ! grep -q '^settle_time_step_factor = 1.0 ' md-$n.toml; then
    echo "run.sh: the scene of granresp scene --preset paper-$n no longer has the keys edited here" >&2
    exit 1
  fi
  for p in static md; do
    d=dep-$p-$n-$s
    if [ ! -f $d/layer.ckpt ]; then
      src="--scene $p-$n.toml"
      /usr/bin/time -f "%e s wall" $B deposit $src --seed $s --out $d --quiet 2> $d.time
    fi
    [ -f resp-$p-$n-$s/summary.json ] || $B respond --layer $d/layer.ckpt --method linear --out resp-$p-$n-$s --no-figures --threads 1 > /dev/null
    echo "done $p $n $s"
  done
done
