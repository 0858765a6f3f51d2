#!/bin/bash
# The step chosen per window (dem.step_choice_window_s, docs/model.md "The step
# chosen per window of the transient step") on draconid96: a window of the DEM
# (all 35,728 grains, coupling.mechanics = "dem", entry.max_dem_time_s = T of
# flight from height H; 1e3 view-factor rays, which set the heat, not the DEM)
# for each case of CASES, run one after the other, ROUNDS times, then
# scripts/step_window_summary.py on them (the first case is the one the others
# are compared with).
# A case is name:binary:window[:local[:substeps]], the window a value of
# dem.step_choice_window_s or "-" for the binary's default (an older binary has
# no such key), local a value of dem.local_step_max_grains (none or "-": the
# default), substeps a value of dem.local_substep_friction (none: the default).
# Usage: H=123e3 T=6e-4 ROUNDS=2 CASES="w0:target/release/dustball-entry:0 w05:target/release/dustball-entry:5e-7" \
#        bash scripts/step_window_draconid96.sh   (after cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
H=${H:-123e3}
T=${T:-6e-4}
ROUNDS=${ROUNDS:-1}
R=${R:-runs/step_window_d96}
CASES=${CASES:-"w0:target/release/dustball-entry:0 w05:target/release/dustball-entry:5e-7"}
mkdir -p "$R"
[ -f "$R/aggregate.parquet" ] || target/release/dustball-aggregate --scene draconid96 --run-dir "$R" > /dev/null
for r in $(seq 1 "$ROUNDS"); do
  for c in $CASES; do
    name=${c%%:*}; rest=${c#*:}; bin=${rest%%:*}; w=${rest#*:}; loc=""; sub=""
    case "$w" in *:*) loc=${w#*:}; w=${w%%:*};; esac
    case "$loc" in *:*) sub=${loc#*:}; loc=${loc%%:*};; esac
    [ "$loc" != "-" ] || loc=""
    d=$R/h${H}_${name}_$r; rm -rf "$d"; mkdir -p "$d"; cp "$R/aggregate.parquet" "$d/"
    extra=(); [ "$w" = "-" ] || extra=(--set "dem.step_choice_window_s=$w")
    [ -z "$loc" ] || extra+=(--set "dem.local_step_max_grains=$loc")
    [ -z "$sub" ] || extra+=(--set "dem.local_substep_friction=\"$sub\"")
    "$bin" --scene draconid96 --run-dir "$d" --set trajectory.initial_height_m="$H" \
      --set 'coupling.mechanics="dem"' --set entry.max_dem_time_s="$T" --set radiation.rays_per_grain=1000 \
      "${extra[@]}" > "$d/summary.json" 2> "$d/stderr.log"
    echo "$d done $(date +%T)" >&2
  done
done
names=$(for c in $CASES; do printf '%s,' "${c%%:*}"; done)
.venv/bin/python scripts/step_window_summary.py "$R" "$H" "${names%,}" "$ROUNDS"
