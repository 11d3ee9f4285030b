#!/usr/bin/env bash
# Strong and weak scaling on 1 and 2 MPI ranks (docs/performance.md, "MPI"): sdpd on 1 process,
# 2 ranks and 2 threads, the same scene at twice the particles on 2 ranks, and LAMMPS on 1 and 2
# ranks where LMP names its binary (its own mpiexec beside it). Prints particle-steps per second
# and rank 0's halo figures from each report.json.
#   HDF5_DIR=/usr/lib/x86_64-linux-gnu/hdf5/mpich cargo build --release --features mpi && LMP=/path/to/lmp benches/mpi_scaling.sh
set -uo pipefail
cd "$(dirname "$0")/.."
SDPD=${SDPD:-target/release/sdpd}
LMP=${LMP:-}
OUT=${OUT:-$(mktemp -d)}
rate() {
  python3 - "$1" "$2" <<'PY'
import json, sys
r = json.load(open(sys.argv[1] + '/report.json')); h = r.get('halo')
s = '%-14s %8d particles %.3e particle-steps/s' % (sys.argv[2], r['particles']['total'], r['particle_steps_per_s'])
if h:
    n = max(1, h['refreshes'])
    s += '  halo %d beside %d, %d B a particle, %.0f B and %.2e s a refresh (%.0f%% of the loop), %d migrated' % (
        h['halo'], h['owned'], h['record_bytes'], h['bytes_sent'] / n, h['seconds'] / n, 100 * h['seconds'] / r['step_loop_s'], h['migrated'])
print(s)
PY
}
sd() { # name ranks(0: no mpiexec) threads scene until sets...
  local name=$1 n=$2 t=$3 scene=$4 until=$5; shift 5
  local dir=$OUT/$name; rm -rf "$dir"
  if [ "$n" = 0 ]; then "$SDPD" run "$scene" --out "$dir" --quiet --threads "$t" --until "$until" "$@" >/dev/null 2>&1
  else mpiexec -n "$n" "$SDPD" run "$scene" --out "$dir" --quiet --threads "$t" --until "$until" "$@" >/dev/null 2>&1; fi
  rate "$dir" "$name"
}
lmp() { # name ranks input vars...
  [ -n "$LMP" ] || return 0
  local name=$1 n=$2 input=$3; shift 3
  "$(dirname "$LMP")/mpiexec" -n "$n" "$LMP" -in "$input" -log "$OUT/$name.log" -screen none "$@" >/dev/null 2>&1
  python3 - "$OUT/$name.log" "$name" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
m = re.search(r'Loop time of ([0-9.e+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms', t)
print('%-14s %8d particles %.3e particle-steps/s' % (sys.argv[2], int(m.group(4)), int(m.group(4)) * int(m.group(3)) / float(m.group(1))))
PY
}
S2=benches/scenes/poiseuille_long.sdpd
S3=benches/scenes/poiseuille_3d.sdpd
sd 2d_1 0 1 $S2 3e-4 --set "spacing=1 mm / 240"
sd 2d_2ranks 2 1 $S2 3e-4 --set "spacing=1 mm / 240"
sd 2d_2threads 0 2 $S2 3e-4 --set "spacing=1 mm / 240"
sd 2d_weak_2ranks 2 1 $S2 3e-4 --set "spacing=1 mm / 240" --set "L=2 mm"
lmp 2d_lmp_1 1 benches/lammps/poiseuille_2d.in -var N 240 -var nx 400 -var steps 150
lmp 2d_lmp_2 2 benches/lammps/poiseuille_2d.in -var N 240 -var nx 400 -var steps 150
lmp 2d_lmp_weak_2 2 benches/lammps/poiseuille_2d.in -var N 240 -var nx 800 -var steps 150
sd 3d_1 0 1 $S3 2e-3 --set "spacing=1 mm / 60"
sd 3d_2ranks 2 1 $S3 2e-3 --set "spacing=1 mm / 60"
sd 3d_2threads 0 2 $S3 2e-3 --set "spacing=1 mm / 60"
sd 3d_weak_2ranks 2 1 $S3 2e-3 --set "spacing=1 mm / 60" --set "L=2 mm"
lmp 3d_lmp_1 1 benches/lammps/poiseuille_3d.in -var N 60 -var nx 40 -var steps 30
lmp 3d_lmp_2 2 benches/lammps/poiseuille_3d.in -var N 60 -var nx 40 -var steps 30
lmp 3d_lmp_weak_2 2 benches/lammps/poiseuille_3d.in -var N 60 -var nx 57 -var steps 30
