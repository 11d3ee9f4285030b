#!/usr/bin/env bash
# Each rank's peak memory (resident set, from /usr/bin/time) on 1 process and on RANKS ranks: a 3D
# periodic box whose only outputs are snapshots, the checkpoint and the report
# (benches/scenes/shear_wave_3d.sdpd, n³ particles), and the 3D channel with a profile, the error
# against the exact solution and the walls' loads, which rank 0 reads whole
# (benches/scenes/poiseuille_3d.sdpd). docs/performance.md, "MPI", has the figures.
#   HDF5_DIR=/usr/lib/x86_64-linux-gnu/hdf5/mpich cargo build --release --features mpi && benches/mpi_memory.sh
set -uo pipefail
cd "$(dirname "$0")/.."
SDPD=${SDPD:-target/release/sdpd}
RANKS=${RANKS:-2}
N=${N:-48}
UNTIL=${UNTIL:-2e-3}
OUT=${OUT:-$(mktemp -d)}
one() { # name ranks(0: no mpiexec) scene sets...
  local name=$1 n=$2 scene=$3 dir=$OUT/$1; shift 3; rm -rf "$dir"; mkdir -p "$dir"
  # One file per process: its peak resident set, in kB.
  local cmd=(bash -c 'exec /usr/bin/time -f %M -o "$0/rss.$$" "$@"' "$dir" "$SDPD" run "$scene" --out "$dir/out"
    --quiet --threads 1 --until "$UNTIL" "$@")
  if [ "$n" = 0 ]; then "${cmd[@]}" >/dev/null 2>&1; else mpiexec -n "$n" "${cmd[@]}" >/dev/null 2>&1; fi
  python3 - "$dir" "$name" <<'PY'
import glob, json, sys
d, name = sys.argv[1], sys.argv[2]
r = json.load(open(d + '/out/report.json'))
rss = sorted(int(open(f).read().split()[-1]) for f in glob.glob(d + '/rss.*'))
g = (r.get('halo') or {}).get('gathers', '-')
print('%-20s %8d particles %3d steps  peak RSS per rank %s MiB  gathers %s  wall %.1f s' % (
    name, r['particles']['total'], r['steps'], ' '.join('%.0f' % (k / 1024) for k in rss), g, r['wall_time_s']))
PY
}
one box_1 0 benches/scenes/shear_wave_3d.sdpd --set "n=$N"
one box_${RANKS}ranks "$RANKS" benches/scenes/shear_wave_3d.sdpd --set "n=$N"
one channel_1 0 benches/scenes/poiseuille_3d.sdpd --set "spacing=1 mm / $N"
one channel_${RANKS}ranks "$RANKS" benches/scenes/poiseuille_3d.sdpd --set "spacing=1 mm / $N"
