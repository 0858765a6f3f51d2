#!/usr/bin/env python3
"""The creep step (dem.creep_step_factor; docs/model.md, "The creep step") on
the compression at 200 km: the `small` scene's 396-grain aggregate in the DEM
from the first step (scripts/compression.py's cases, the rolling and twisting
damping as printed, draconid96's reading), for --time-s of flight, with:
- fixed:   every step dem.time_step_s = 1e-8 s (dem.quiet_step_factor = 1);
- quiet:   the quiet step alone (dem.creep_step_factor = 1: the default before
           2026-12-22's fifteenth session);
- creep:   5e-8 s while every pair creeps (dem.creep_step_factor = 5, the
           default from 2026-12-22 to 2026-12-25's eighteenth session);
- creep3:  dem.creep_step_factor = 3;
- creep7, creep10, creep14: dem.creep_step_factor = 7, 10 (1e-7 s, the
           default since 2026-12-25's eighteenth session), 14;
- fine:    every step 5e-9 s (the fixed step's own error);
- win1, win05, win025: the default with the step chosen again every 1, 0.5
           and 0.25 µs (dem.step_choice_window_s);
- nolocal: the default without local stepping (dem.local_step_max_grains = 0,
           the default before 2026-12-25's twentieth session);
- local:   the default (local stepping of up to 2000 grains).
The cases before `local` run without local stepping (as they were measured).
For each it reports, against the fixed run: the largest porosity difference
over the history, the end porosity, R_g, creep speed, bond counters, the rms
non-rigid displacement between the two runs' separated grains (after the best
rigid fit) as a fraction of the fixed run's own non-rigid displacement, the
share of transient steps at each DEM step (dem_step_s) and the DEM's wall time.
Usage: python3 scripts/creep_step_small.py [--time-s 0.02] [--jobs 2]
Writes runs/creep_step_small/creep_step.md. One thread per case.
"""
import argparse
import concurrent.futures as cf
import os
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np
import pandas as pd

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from rigid_fit import non_rigid_rms  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release"
OUT = ROOT / "runs" / "creep_step_small"
CASES = {
    "fixed": ["dem.quiet_step_factor=1"],
    "quiet": ["dem.creep_step_factor=1"],
    "creep": ["dem.creep_step_factor=5"],
    "creep3": ["dem.creep_step_factor=3"],
    "creep7": ["dem.creep_step_factor=7"],
    "creep10": ["dem.creep_step_factor=10"],
    "creep14": ["dem.creep_step_factor=14"],
    "fine": ["dem.quiet_step_factor=1", "dem.time_step_s=5e-9", "coupling.dem_steps_per_transient_step=1000"],
    # the step chosen again in windows of the transient step (dem.step_choice_window_s, nineteenth session)
    "win1": ["dem.step_choice_window_s=1e-6"],
    "win05": ["dem.step_choice_window_s=5e-7"],
    "win025": ["dem.step_choice_window_s=2.5e-7"],
    # the pairs a long step cannot resolve in substeps (dem.local_step_max_grains, twentieth session)
    "nolocal": ["dem.local_step_max_grains=0"],
    "local": [],
}
# (the cases measured before local stepping existed keep it off)
for _n in list(CASES)[: list(CASES).index("nolocal")]:
    CASES[_n] = ["dem.local_step_max_grains=0", *CASES[_n]]
XYZ = ["x_m", "y_m", "z_m"]


def run(name, t):
    d = OUT / name
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    shutil.copy(OUT / "aggregate" / "aggregate.parquet", d / "aggregate.parquet")
    sets = ['coupling.mechanics="dem"', f"entry.max_dem_time_s={t}", f"entry.snapshot_interval_s={t}",
            'dem.roll_twist_damping="as-printed"', *CASES[name]]
    args = [str(BIN / "dustball-entry"), "--config", str(ROOT / "pipeline.toml"), "--scene", "small", "--run-dir", str(d), "--quiet"]
    for s in sets:
        args += ["--set", s]
    t0 = time.time()
    out = subprocess.run(args, capture_output=True, text=True, env={**os.environ, "RAYON_NUM_THREADS": "1"})
    if out.returncode != 0:
        raise RuntimeError(f"{name}: {out.stderr}")
    return name, time.time() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--time-s", type=float, default=0.02)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cases", default=",".join(CASES))
    a = ap.parse_args()
    (OUT / "aggregate").mkdir(parents=True, exist_ok=True)
    subprocess.run([str(BIN / "dustball-aggregate"), "--config", str(ROOT / "pipeline.toml"), "--scene", "small",
                    "--run-dir", str(OUT / "aggregate")], check=True, capture_output=True)
    names = a.cases.split(",")
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        wall = dict(ex.map(lambda n: run(n, a.time_s), names))
    agg = pd.read_parquet(OUT / "aggregate" / "aggregate.parquet").sort_values("grain_id")
    m = agg["mass_kg"].to_numpy()
    load = lambda n: (pd.read_parquet(OUT / n / "entry_history.parquet"),
                      pd.read_parquet(OUT / n / "separated.parquet").sort_values("grain_id")[XYZ].to_numpy())
    hr, xr = load("fixed")
    own = non_rigid_rms(agg[XYZ].to_numpy(), xr, m)
    lines = [f"{a.time_s} s of flight at 200 km; the fixed run's rms non-rigid displacement {own:.3e} m, porosity "
             f"{hr.porosity.iloc[0]:.5f} -> {hr.porosity.iloc[-1]:.5f}", "",
             "| case | max porosity difference | porosity at end | R_g change | creep at end (m/s) | bonds formed / broken | yielding at end "
             "| non-rigid displacement from fixed (of its own) | transient steps at each (shortest) DEM step; the mean step | DEM wall (s) | run wall (s) |",
             "|" + "---|" * 11]
    for n in names:
        h, x = load(n)
        k = min(len(h), len(hr))
        dp = np.abs(h.porosity.to_numpy()[:k] - hr.porosity.to_numpy()[:k]).max()
        dd = non_rigid_rms(xr, x, m) / own
        share = ", ".join(f"{s:.3g} s: {100 * v:.0f} %" for s, v in h["dem_step_s"].value_counts(normalize=True).sort_index().items())
        if "dem_steps" in h and h["dem_steps"].iloc[-1] > 0:
            share += f"; mean {h.time_s.iloc[-1] / h.dem_steps.iloc[-1]:.3g} s"
        lines.append(f"| {n} | {dp:.2e} | {h.porosity.iloc[-1]:.5f} | {100 * (h.radius_of_gyration_m.iloc[-1] / h.radius_of_gyration_m.iloc[0] - 1):+.4f} % "
                     f"| {h.creep_speed_m_s.iloc[-1]:.3e} | {h.bonds_formed.iloc[-1]} / {h.bonds_broken.iloc[-1]} | {h.yielding_contacts.iloc[-1]} "
                     f"| {dd:.2e} | {share} | {h.wall_dem_s.iloc[-1]:.1f} | {wall[n]:.1f} |")
    (OUT / "creep_step.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
