#!/bin/bash
# Two DEM settings A and B on the same window of draconid96's DEM (all 35,728
# grains, coupling.mechanics = "dem", entry.max_dem_time_s = T of flight from
# height H; 1e3 view-factor rays), alternated ROUNDS times (A first). For each
# run: the wall time per 5 µs transient step (median over the whole window and
# over its part after FROM seconds of DEM, where bonds break), the flight per
# wall second over the DEM phase, the share of transient steps at each DEM step;
# per round, the rms non-rigid displacement between the two runs' grains against
# each run's own, and the bond counters.
# A_NAME, B_NAME: labels (also the run folders' names); A_SETS, B_SETS: the
# `--set` arguments of each, space-separated key=value (no spaces inside).
# Usage: A_NAME=off A_SETS="dem.quiet_gap_test=false" B_NAME=on B_SETS="dem.quiet_gap_test=true" \
#        H=123e3 T=6e-4 FROM=3.5e-4 ROUNDS=1 bash scripts/ab_draconid96.sh   (after cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
H=${H:-123e3}
T=${T:-6e-4}
FROM=${FROM:-3.5e-4}
ROUNDS=${ROUNDS:-1}
R=${R:-runs/ab_d96}
A_NAME=${A_NAME:?A_NAME} B_NAME=${B_NAME:?B_NAME}
A_SETS=${A_SETS:-} B_SETS=${B_SETS:-}
mkdir -p "$R"
[ -f "$R/aggregate.parquet" ] || target/release/dustball-aggregate --scene draconid96 --run-dir "$R" > /dev/null
for r in $(seq 1 "$ROUNDS"); do
  for c in A B; do
    if [ "$c" = A ]; then name=$A_NAME; kv=$A_SETS; else name=$B_NAME; kv=$B_SETS; fi
    sets=()
    for s in $kv; do sets+=(--set "$s"); done
    d=$R/h${H}_${name}_$r; rm -rf "$d"; mkdir -p "$d"; cp "$R/aggregate.parquet" "$d/"
    target/release/dustball-entry --scene draconid96 --run-dir "$d" --set trajectory.initial_height_m="$H" \
      --set 'coupling.mechanics="dem"' --set entry.max_dem_time_s="$T" --set radiation.rays_per_grain=1000 \
      "${sets[@]}" > "$d/summary.json" 2> "$d/stderr.log"
  done
done
H=$H ROUNDS=$ROUNDS R=$R FROM=$FROM A_NAME=$A_NAME B_NAME=$B_NAME A_SETS=$A_SETS B_SETS=$B_SETS .venv/bin/python - <<'PY'
import json, os, statistics as st, sys
import polars as pl
sys.path.insert(0, "scripts")
from rigid_fit import non_rigid_rms
R, H, rounds, start = os.environ["R"], os.environ["H"], int(os.environ["ROUNDS"]), float(os.environ["FROM"])
names = {os.environ["A_NAME"]: os.environ["A_SETS"], os.environ["B_NAME"]: os.environ["B_SETS"]}
xyz = ["x_m", "y_m", "z_m"]
agg = pl.read_parquet(f"{R}/aggregate.parquet").sort("grain_id")
m = agg["mass_kg"].to_numpy()
print(f"height {H} m")
print(f"| round | settings | per 5 µs step, median: all / after {start:g} s (s) | flight µs/s at those medians | DEM phase (s) | flight µs/s over it | transient steps at each DEM step |")
print("|---|---|---|---|---|---|---|")
for r in range(1, rounds + 1):
    runs = {}
    for c, sets in names.items():
        d = f"{R}/h{H}_{c}_{r}"
        h = pl.read_parquet(f"{d}/entry_history.parquet")
        s = json.load(open(f"{d}/summary.json"))["coupled"]
        w = [0.0] + h["wall_dem_s"].to_list()
        t = h["time_s"].to_list()
        steps = [(tb, b - a) for a, b, tb in zip(w, w[1:], t)][1:]
        dt = t[1] - t[0]
        med = st.median(x for _, x in steps)
        late = [x for tb, x in steps if tb - t[0] >= start]
        med_late = st.median(late) if late else float("nan")
        share = h["dem_step_s"].value_counts(normalize=True).sort("dem_step_s")
        shares = ", ".join(f"{a:.3g} s: {100 * b:.0f} %" for a, b in share.iter_rows())
        print(f"| {r} | {c} ({sets or 'defaults'}) | {med:.3f} / {med_late:.3f} | {dt / med * 1e6:.2f} / {dt / med_late * 1e6:.2f} | {s['wall_dem_s']:.1f} | "
              f"{s['dem_time_s'] / s['wall_dem_s'] * 1e6:.2f} | {shares} |")
        runs[c] = (h, pl.read_parquet(f"{d}/separated.parquet").sort("grain_id"))
    (a_name, (h1, s1)), (b_name, (h2, s2)) = runs.items()
    a, x1, x2 = agg.select(xyz).to_numpy(), s1.select(xyz).to_numpy(), s2.select(xyz).to_numpy()
    d1, d2, dd = non_rigid_rms(a, x1, m), non_rigid_rms(a, x2, m), non_rigid_rms(x1, x2, m)
    print(f"round {r}: non-rigid displacement from the aggregate {d1:.3e} m ({a_name}) and {d2:.3e} m ({b_name}); between the two "
          f"{dd:.3e} m = {dd / d1:.2e} of it")
    for col in ("porosity", "radius_of_gyration_m", "creep_speed_m_s", "bonds", "bonds_formed", "bonds_broken", "yielding_contacts", "dem_step_retries"):
        print(f"  {col}: {a_name} {h1[col][-1]}  {b_name} {h2[col][-1]}")
PY
