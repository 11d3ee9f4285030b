#!/usr/bin/env bash
# Every shipped scene (scenarios/, scenarios/stress/, docs/cases/) for STEPS steps (default 200) on
# one process and on RANKS MPI ranks (default 2): the same snapshots.h5 (`sdpd compare`, zero
# tolerance), every CSV byte for byte, and the same report.json but for its timings and halo
# figures. One line a scene.
#   HDF5_DIR=/usr/lib/x86_64-linux-gnu/hdf5/mpich cargo build --release --features mpi && benches/mpi_every_scene.sh
set -uo pipefail
cd "$(dirname "$0")/.."
SDPD=${SDPD:-target/release/sdpd}
OUT=${OUT:-$(mktemp -d)}
RANKS=${RANKS:-2}
same_report() {
  python3 - "$1" "$2" <<'PY'
import json, sys
def clean(x):
    if isinstance(x, dict):
        return {k: clean(v) for k, v in x.items() if k not in ('ranks', 'halo', 'threads', 'particle_steps_per_s')
                and not k.endswith('_s') and not k.endswith('seconds')}
    return [clean(v) for v in x] if isinstance(x, list) else x
a, b = (clean(json.load(open(p))) for p in sys.argv[1:3])
diff = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
print('report same' if not diff else 'report differs: ' + ' '.join(diff))
PY
}
for f in scenarios/*.sdpd scenarios/stress/*.sdpd docs/cases/*.sdpd; do
  dt=$("$SDPD" lower "$f" 2>/dev/null | grep -oP "^time step (auto|fixed) \K[0-9.e+-]+")
  [ -z "$dt" ] && { echo "$f: no time step"; continue; }
  until=$(python3 -c "print(${STEPS:-200} * $dt)")
  one=$OUT/one; many=$OUT/many; rm -rf "$one" "$many"
  "$SDPD" run "$f" --out "$one" --until "$until" --quiet --threads 1 >/dev/null 2>&1; c1=$?
  mpiexec -n "$RANKS" "$SDPD" run "$f" --out "$many" --until "$until" --quiet --threads 1 >/dev/null 2>&1; c2=$?
  line="exit $c1/$c2"
  [ -f "$one/snapshots.h5" ] && line="$line; snapshots $("$SDPD" compare "$one/snapshots.h5" "$many/snapshots.h5" 2>&1 | head -1 | grep -o 'agree\|differ')"
  n=0; bad=""
  for c in "$one"/*.csv; do [ -f "$c" ] || continue; n=$((n + 1)); cmp -s "$c" "$many/$(basename "$c")" || bad="$bad $(basename "$c")"; done
  echo "$f: $line; $n csv${bad:+, differ:$bad}; $([ -f "$one/report.json" ] && same_report "$one/report.json" "$many/report.json")"
done
