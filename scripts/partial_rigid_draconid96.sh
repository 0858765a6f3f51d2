#!/bin/bash
# Issue 19's figure: flight time per wall second on draconid96 through the
# start of its break-up, "partial-rigid" against "dem", in one sitting.
# A window of the DEM at 123 km (all 35,728 grains, entry.max_dem_time_s of
# flight, 100 µs by default; 1e3 view-factor rays to keep each run near a
# minute: the rays set the heat, not the DEM), the two mechanics alternated
# ROUNDS times (2 by default). For each run it prints the wall time per 5 µs
# transient step (median and best: the machine's speed drifts within a run),
# the flight per wall second at both, the whole run's DEM wall time (with
# "partial-rigid"'s rigid/DEM probe), the share of grain-steps the DEM
# integrated and the most rigid clusters and ballistic grains of any row;
# then whether each "partial-rigid" run's history and separated grains equal
# those of the "dem" run of its round (wall times aside).
# Usage: bash scripts/partial_rigid_draconid96.sh   (after cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
T=${T:-100e-6}
ROUNDS=${ROUNDS:-2}
R=runs/partial_rigid_d96
mkdir -p $R
[ -f $R/aggregate.parquet ] || target/release/dustball-aggregate --scene draconid96 --run-dir $R > /dev/null
for r in $(seq 1 "$ROUNDS"); do
  for m in dem partial-rigid; do
    d=$R/${m}_$r; rm -rf "$d"; mkdir -p "$d"; cp $R/aggregate.parquet "$d/"
    target/release/dustball-entry --scene draconid96 --run-dir "$d" --set trajectory.initial_height_m=123e3 \
      --set "coupling.mechanics=\"$m\"" --set entry.max_dem_time_s="$T" --set radiation.rays_per_grain=1000 \
      > "$d/summary.json" 2> "$d/stderr.log"
  done
done
ROUNDS=$ROUNDS R=$R .venv/bin/python - <<'PY'
import json, os, statistics as st, polars as pl
R, rounds = os.environ["R"], int(os.environ["ROUNDS"])
print("| round | mechanics | per 5 µs step, median / best (s) | flight µs/s at median / best | whole DEM phase (s) | flight µs/s whole | probes | grain-steps in the DEM | most clusters / ballistic |")
print("|---|---|---|---|---|---|---|---|---|")
for r in range(1, rounds + 1):
    for m in ("dem", "partial-rigid"):
        d = f"{R}/{m}_{r}"
        h = pl.read_parquet(f"{d}/entry_history.parquet")
        s = json.load(open(f"{d}/summary.json"))["coupled"]
        w = [0.0] + h["wall_dem_s"].to_list()
        steps = [b - a for a, b in zip(w, w[1:])][1:]
        dt = h["time_s"][1] - h["time_s"][0]
        med, best = st.median(steps), min(steps)
        print(f"| {r} | `\"{m}\"` | {med:.3f} / {best:.3f} | {dt / med * 1e6:.2f} / {dt / best * 1e6:.2f} | {s['wall_dem_s']:.1f} | "
              f"{s['dem_time_s'] / s['wall_dem_s'] * 1e6:.2f} | {s['rigid_probes']} | {100 * s['dem_grain_fraction']:.1f} % | "
              f"{h['rigid_clusters'].max()} / {h['ballistic_grains'].max()} |")
    for f in ("entry_history.parquet", "separated.parquet"):
        a, b = (pl.read_parquet(f"{R}/{m}_{r}/{f}") for m in ("dem", "partial-rigid"))
        cols = [c for c in a.columns if not c.startswith("wall_")]
        print(f"round {r}: {f} of the two mechanics", "equal" if a.select(cols).equals(b.select(cols)) else "DIFFERENT")
h = pl.read_parquet(f"{R}/dem_1/entry_history.parquet")
print("history of dem_1 (time_s, yielding_contacts, creep_speed_m_s, bonds, porosity):")
print(h.select(["time_s", "yielding_contacts", "creep_speed_m_s", "bonds", "porosity"]).gather_every(4))
PY
