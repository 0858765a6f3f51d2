#!/bin/bash
# Issue 16: the checkpoint and resume on draconid96's DEM phase. A 50 µs window
# of the DEM at 123 km (all 35,728 grains; 100 view-factor rays and 2e5
# molecules to keep it to a minute) run whole, and run again killed (SIGKILL)
# KILL_S s in and resumed; the two runs' entry_history.parquet and
# separated.parquet must be equal, wall times aside (KILL_S: when to kill;
# 6 s by default since 2026-12-25: at 4.5 s no checkpoint had been written
# yet on machine B that day, with the warm-started damper sweep; 4.5 s after
# the DEM's creep step (2026-12-22, fifteenth session: the stage's run took
# 5.4 s, 3.1 s of it in the DEM); 8 s in Morton order before, 14 s before). The DEM phase reaches a
# boundary (where checkpoints are written) every coupling.dem_boundary_interval_s
# of flight, here 1e-5 s, and a checkpoint every 3 s of wall time.
# Usage: bash scripts/resume_check_draconid96.sh   (after cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
S=(--set trajectory.initial_height_m=123e3 --set entry.max_dem_time_s=5e-5 --set radiation.rays_per_grain=100
   --set flow.molecules=200000 --set 'coupling.mechanics="dem"' --set entry.checkpoint_interval_s=3
   --set coupling.dem_boundary_interval_s=1e-5)
mkdir -p runs/resume_d96
[ -f runs/resume_d96/aggregate.parquet ] || target/release/dustball-aggregate --scene draconid96 --run-dir runs/resume_d96 > /dev/null
for d in whole killed; do rm -rf runs/resume_d96/$d; mkdir -p runs/resume_d96/$d; cp runs/resume_d96/aggregate.parquet runs/resume_d96/$d/; done
target/release/dustball-entry --scene draconid96 --run-dir runs/resume_d96/whole "${S[@]}" > runs/resume_d96/whole.log 2>&1
target/release/dustball-entry --scene draconid96 --run-dir runs/resume_d96/killed "${S[@]}" > runs/resume_d96/killed.log 2>&1 &
pid=$!
sleep "${KILL_S:-6}"
kill -9 $pid 2> /dev/null && echo "killed ${KILL_S:-6} s in" || { echo "the run ended before it was killed: lengthen it"; exit 1; }
wait $pid 2> /dev/null || true
[ -f runs/resume_d96/killed/entry_checkpoint.bin ] || { echo "no checkpoint within ${KILL_S:-6} s"; exit 1; }
target/release/dustball-entry --scene draconid96 --run-dir runs/resume_d96/killed "${S[@]}" --resume > runs/resume_d96/resumed.log 2>&1
grep -q '"resumed": true' runs/resume_d96/resumed.log
.venv/bin/python - <<'PY'
import polars as pl, sys
bad = 0
for f in ["entry_history.parquet", "separated.parquet"]:
    a, b = (pl.read_parquet(f"runs/resume_d96/{d}/{f}") for d in ("whole", "killed"))
    cols = [c for c in a.columns if not c.startswith("wall_")]
    same = a.select(cols).equals(b.select(cols))
    print(f, a.shape, "equal" if same else "DIFFERENT")
    bad += not same
sys.exit(bad)
PY
