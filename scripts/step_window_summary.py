#!/usr/bin/env python3
"""Summarises runs of scripts/step_window_draconid96.sh: for each case and
round, the wall time per 5 µs transient step (median), the DEM phase's wall
time and flight per wall second, the DEM steps taken (the history's
`dem_steps`; from `dem_step_s` for a binary without that column) and the mean
step, the bond counters and porosity at the end, and the rms non-rigid
displacement between the case's grains and the first case's (after the best
rigid fit), against the first case's own non-rigid displacement from the
aggregate.
With FROM=<s> in the environment it also gives the flight per wall second and
the DEM steps after FROM seconds of DEM (where bonds break).
Usage: python3 scripts/step_window_summary.py <run folder> <height> <case,case,...> <rounds>
"""
import os
import json, sys, statistics as st
import numpy as np, polars as pl
sys.path.insert(0, "scripts")
from rigid_fit import non_rigid_rms

R, H, cases, rounds = sys.argv[1], sys.argv[2], sys.argv[3].split(","), int(sys.argv[4])
xyz = ["x_m", "y_m", "z_m"]
agg = pl.read_parquet(f"{R}/aggregate.parquet").sort("grain_id")
m, a = agg["mass_kg"].to_numpy(), agg.select(xyz).to_numpy()
print(f"height {H} m; the difference is from the first case of the same round")
FROM = float(os.environ["FROM"]) if os.environ.get("FROM") else None
after = f" | after {FROM} s: flight µs/s, DEM steps" if FROM else ""
print("| round | case | per 5 µs step, median (s) | DEM phase (s) | flight µs/s | DEM steps | mean step (s) | transient steps at each shortest step | bonds broken / formed | porosity | apart from the first case (of its deformation)" + after + " |")
print("|---|---|---|---|---|---|---|---|---|---|---|" + ("---|" if FROM else ""))
for r in range(1, rounds + 1):
    ref = None
    for c in cases:
        d = f"{R}/h{H}_{c}_{r}"
        h = pl.read_parquet(f"{d}/entry_history.parquet")
        s = json.load(open(f"{d}/summary.json"))["coupled"]
        w = [0.0] + h["wall_dem_s"].to_list()
        steps = [b - x for x, b in zip(w, w[1:])][1:]
        t = np.diff(np.r_[0.0, h["time_s"].to_numpy()])
        n = int(h["dem_steps"][-1]) if "dem_steps" in h.columns else int(round(float(np.sum(t / h["dem_step_s"].to_numpy()))))
        sep = pl.read_parquet(f"{d}/separated.parquet").sort("grain_id").select(xyz).to_numpy()
        if ref is None:
            ref, dref = sep, non_rigid_rms(a, sep, m)
        dd = non_rigid_rms(ref, sep, m)
        share = h["dem_step_s"].value_counts(normalize=True).sort("dem_step_s")
        tail = ""
        if FROM:
            i = int(np.searchsorted(h["time_s"].to_numpy(), FROM - 1e-12))
            cum = np.cumsum(t / h["dem_step_s"].to_numpy()) if "dem_steps" not in h.columns else h["dem_steps"].to_numpy()
            tail = f" | {(h['time_s'][-1] - h['time_s'][i]) / (w[-1] - w[i + 1]) * 1e6:.2f}, {int(round(cum[-1] - cum[i]))}"
        shares = ", ".join(f"{x:.3g} s: {100 * y:.0f} %" for x, y in share.iter_rows())
        print(f"| {r} | {c} | {st.median(steps):.3f} | {s['wall_dem_s']:.1f} | {s['dem_time_s'] / s['wall_dem_s'] * 1e6:.2f} | {n} | "
              f"{s['dem_time_s'] / n:.3g} | {shares} | {h['bonds_broken'][-1]} / {h['bonds_formed'][-1]} | {h['porosity'][-1]:.9f} | "
              f"{dd:.2e} m = {dd / dref:.2e}{tail} |")
