#!/bin/bash
# The warm-started damper sweep (dem.damper_warm_start with dem.quiet_step_factor
# = 2.5, docs/model.md "The warm-started damper sweep") on draconid96 against the
# cold sweep at the quiet step 1.25e-8 s (the default before 2026-12-25): a
# window of the DEM (all 35,728 grains, coupling.mechanics = "dem",
# entry.max_dem_time_s = T of flight from height H; 1e3 view-factor rays),
# alternated ROUNDS times. For each run: the wall time per 5 µs transient step
# (median over the whole window and over its part after FROM seconds of DEM,
# where bonds break), the flight per wall second over the DEM phase, the share
# of transient steps at each DEM step; per round, the rms non-rigid displacement
# between the two runs' grains against each run's own, and the bond counters.
# Usage: H=123e3 T=6e-4 FROM=3.5e-4 ROUNDS=1 bash scripts/warm_start_draconid96.sh   (after cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
H=${H:-123e3}
T=${T:-6e-4}
FROM=${FROM:-3.5e-4}
ROUNDS=${ROUNDS:-1}
R=runs/warm_start_d96
mkdir -p $R
[ -f $R/aggregate.parquet ] || target/release/dustball-aggregate --scene draconid96 --run-dir $R > /dev/null
for r in $(seq 1 "$ROUNDS"); do
  for c in cold warm; do
    d=$R/h${H}_${c}_$r; rm -rf "$d"; mkdir -p "$d"; cp $R/aggregate.parquet "$d/"
    if [ "$c" = warm ]; then sets=(--set dem.damper_warm_start=true --set dem.quiet_step_factor=2.5)
    else sets=(--set dem.damper_warm_start=false --set dem.quiet_step_factor=1.25); fi
    target/release/dustball-entry --scene draconid96 --run-dir "$d" --set trajectory.initial_height_m="$H" \
      --set 'coupling.mechanics="dem"' --set entry.max_dem_time_s="$T" --set radiation.rays_per_grain=1000 \
      "${sets[@]}" > "$d/summary.json" 2> "$d/stderr.log"
  done
done
H=$H ROUNDS=$ROUNDS R=$R FROM=$FROM .venv/bin/python - <<'PY'
import json, os, statistics as st, sys
import polars as pl
sys.path.insert(0, "scripts")
from rigid_fit import non_rigid_rms
R, H, rounds, start = os.environ["R"], os.environ["H"], int(os.environ["ROUNDS"]), float(os.environ["FROM"])
xyz = ["x_m", "y_m", "z_m"]
agg = pl.read_parquet(f"{R}/aggregate.parquet").sort("grain_id")
m = agg["mass_kg"].to_numpy()
print(f"height {H} m")
print(f"| round | damper sweep | per 5 µs step, median: all / after {start:g} s (s) | flight µs/s at those medians | DEM phase (s) | flight µs/s over it | transient steps at each DEM step |")
print("|---|---|---|---|---|---|---|")
for r in range(1, rounds + 1):
    runs = {}
    for c in ("cold", "warm"):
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
        name = "cold, quiet step 1.25e-8 s" if c == "cold" else "warm-started, quiet step 2.5e-8 s"
        print(f"| {r} | {name} | {med:.3f} / {med_late:.3f} | {dt / med * 1e6:.2f} / {dt / med_late * 1e6:.2f} | {s['wall_dem_s']:.1f} | "
              f"{s['dem_time_s'] / s['wall_dem_s'] * 1e6:.2f} | {shares} |")
        runs[c] = (h, pl.read_parquet(f"{d}/separated.parquet").sort("grain_id"))
    (h1, s1), (h2, s2) = runs["cold"], runs["warm"]
    a, x1, x2 = agg.select(xyz).to_numpy(), s1.select(xyz).to_numpy(), s2.select(xyz).to_numpy()
    d1, d2, dd = non_rigid_rms(a, x1, m), non_rigid_rms(a, x2, m), non_rigid_rms(x1, x2, m)
    print(f"round {r}: non-rigid displacement from the aggregate {d1:.3e} m (cold) and {d2:.3e} m (warm); between the two "
          f"{dd:.3e} m = {dd / d1:.2e} of it")
    for col in ("porosity", "radius_of_gyration_m", "creep_speed_m_s", "bonds", "bonds_formed", "bonds_broken", "yielding_contacts", "dem_step_retries"):
        print(f"  {col}: cold {h1[col][-1]}  warm {h2[col][-1]}")
PY
