#!/bin/bash
# The creep step (dem.creep_step_factor, docs/model.md "The creep step") on
# draconid96: a window of the DEM (all 35,728 grains, coupling.mechanics =
# "dem", entry.max_dem_time_s = T of flight from height H; 1e3 view-factor
# rays, which set the heat, not the DEM) with the creep step (the default) and
# without it (dem.creep_step_factor = 1: the quiet step alone, the default
# before 2026-12-22's fifteenth session), alternated ROUNDS times. For each
# run: the wall time per 5 µs transient step (median and best), the flight per
# wall second over the DEM phase, and the share of transient steps at each DEM
# step (the history's dem_step_s); then, per round, the two runs' difference:
# the rms non-rigid displacement between their separated grains (after the
# best rigid fit) against each run's own non-rigid displacement from the
# aggregate, the porosity and the bond counters.
# Usage: H=200e3 T=1e-3 ROUNDS=1 bash scripts/creep_step_draconid96.sh   (after cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
H=${H:-200e3}
T=${T:-1e-3}
ROUNDS=${ROUNDS:-1}
R=runs/creep_step_d96
mkdir -p $R
[ -f $R/aggregate.parquet ] || target/release/dustball-aggregate --scene draconid96 --run-dir $R > /dev/null
for r in $(seq 1 "$ROUNDS"); do
  for c in 1 default; do
    d=$R/h${H}_creep${c}_$r; rm -rf "$d"; mkdir -p "$d"; cp $R/aggregate.parquet "$d/"
    extra=(); [ "$c" = default ] || extra=(--set "dem.creep_step_factor=$c")
    target/release/dustball-entry --scene draconid96 --run-dir "$d" --set trajectory.initial_height_m="$H" \
      --set 'coupling.mechanics="dem"' --set entry.max_dem_time_s="$T" --set radiation.rays_per_grain=1000 \
      "${extra[@]}" > "$d/summary.json" 2> "$d/stderr.log"
  done
done
H=$H ROUNDS=$ROUNDS R=$R .venv/bin/python - <<'PY'
import json, os, statistics as st, sys
import numpy as np, polars as pl
sys.path.insert(0, "scripts")
from rigid_fit import non_rigid_rms
R, H, rounds = os.environ["R"], os.environ["H"], int(os.environ["ROUNDS"])
xyz = ["x_m", "y_m", "z_m"]
agg = pl.read_parquet(f"{R}/aggregate.parquet").sort("grain_id")
m = agg["mass_kg"].to_numpy()
print(f"height {H} m")
print("| round | creep step | per 5 µs step, median / best (s) | flight µs/s at median / best | DEM phase (s) | flight µs/s over it | transient steps at each DEM step |")
print("|---|---|---|---|---|---|---|")
for r in range(1, rounds + 1):
    sep = {}
    for c in ("1", "default"):
        d = f"{R}/h{H}_creep{c}_{r}"
        h = pl.read_parquet(f"{d}/entry_history.parquet")
        s = json.load(open(f"{d}/summary.json"))["coupled"]
        w = [0.0] + h["wall_dem_s"].to_list()
        steps = [b - a for a, b in zip(w, w[1:])][1:]
        dt = h["time_s"][1] - h["time_s"][0]
        med, best = st.median(steps), min(steps)
        share = h["dem_step_s"].value_counts(normalize=True).sort("dem_step_s")
        shares = ", ".join(f"{a:.3g} s: {100 * b:.0f} %" for a, b in share.iter_rows())
        name = "off (dem.creep_step_factor = 1)" if c == "1" else "on (default, 5)"
        print(f"| {r} | {name} | {med:.3f} / {best:.3f} | {dt / med * 1e6:.2f} / {dt / best * 1e6:.2f} | {s['wall_dem_s']:.1f} | "
              f"{s['dem_time_s'] / s['wall_dem_s'] * 1e6:.2f} | {shares} |")
        sep[c] = (h, pl.read_parquet(f"{d}/separated.parquet").sort("grain_id"))
    (h1, s1), (h2, s2) = sep["1"], sep["default"]
    a, x1, x2 = agg.select(xyz).to_numpy(), s1.select(xyz).to_numpy(), s2.select(xyz).to_numpy()
    d1, d2, dd = non_rigid_rms(a, x1, m), non_rigid_rms(a, x2, m), non_rigid_rms(x1, x2, m)
    print(f"round {r}: non-rigid displacement from the aggregate {d1:.3e} m (off) and {d2:.3e} m (on); between the two "
          f"{dd:.3e} m = {dd / d1:.2e} of it")
    for col in ("porosity", "radius_of_gyration_m", "creep_speed_m_s", "bonds", "bonds_formed", "bonds_broken", "yielding_contacts"):
        print(f"  {col}: off {h1[col][-1]}  on {h2[col][-1]}")
PY
