#!/usr/bin/env python3
"""The compression experiment of issue 18 (docs/validation.md, "Compression
at 200 km"): the `small` scene's aggregate at 200 km, in the DEM from the
first step (coupling.mechanics = "dem"), for a window of flight, with each
reading of the rolling and twisting damping (dem.roll_twist_damping) and
each ξ_yield (material.critical_rolling_displacement_m).

For every case it runs dustball-entry into runs/compression/<case>/ (the
aggregate is built once and copied), then measures from the artifacts:
- porosity against time (entry_history.parquet, every entry.porosity_interval_s)
  and at the end again with scipy's Qhull on separated.parquet (2000 points
  per grain);
- the radius of gyration and the rms creep speed relative to the rigid motion
  (history columns);
- bonds formed and broken (history);
- the rms non-rigid displacement of the grains between aggregate.parquet and
  separated.parquet after the best rigid fit (Kabsch), computed here.

Writes runs/compression/compression.json and compression.md (a table).
Usage: python3 scripts/compression.py [--time-s 0.03] [--jobs 2]
       [--readings consistent,as-printed] [--xi-m 3.2e-9,3.2e-8,9.6e-8]
Cost: about 22 s of wall time per ms of flight per case on one core of
machine A (30 ms runs, 2026-12-17, the machine shared); cases run --jobs at
a time, one thread each (dustball-entry checkpoints each case; this script
always starts afresh).
"""
import argparse
import concurrent.futures as cf
import json
import os
import pathlib
import shutil
import subprocess
import time

import numpy as np
import pandas as pd
from scipy import spatial

from rigid_fit import non_rigid_rms

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release"
OUT = ROOT / "runs" / os.environ.get("DUSTBALL_COMPRESSION_DIR", "compression")


def fibonacci(n):
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    phi = np.pi * (3 - np.sqrt(5)) * np.arange(n)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def hull_porosity(c, r):
    pts = (c[:, None, :] + r[:, None, None] * fibonacci(2000)[None, :, :]).reshape(-1, 3)
    return 1 - (4 / 3 * np.pi * r ** 3).sum() / spatial.ConvexHull(pts).volume


def sets(reading, xi, t):
    return [
        'coupling.mechanics="dem"', f"entry.max_dem_time_s={t}", f"entry.snapshot_interval_s={t}",
        f'dem.roll_twist_damping="{reading}"', f"material.critical_rolling_displacement_m={xi}",
    ]


def run_case(reading, xi, t):
    name = f"{reading}-xi{xi:g}"
    d = OUT / name
    d.mkdir(parents=True, exist_ok=True)
    shutil.copy(OUT / "aggregate" / "aggregate.parquet", d / "aggregate.parquet")
    args = [str(BIN / "dustball-entry"), "--config", str(ROOT / "pipeline.toml"), "--scene", "small", "--run-dir", str(d), "--quiet"]
    for s in sets(reading, xi, t):
        args += ["--set", s]
    t0 = time.time()
    out = subprocess.run(args, capture_output=True, text=True, env={**os.environ, "RAYON_NUM_THREADS": "1"})
    if out.returncode != 0:
        raise RuntimeError(f"{name}: {out.stderr}")
    wall = time.time() - t0
    h = pd.read_parquet(d / "entry_history.parquet")
    agg = pd.read_parquet(d / "aggregate.parquet").sort_values("grain_id")
    sep = pd.read_parquet(d / "separated.parquet").sort_values("grain_id")
    xyz = ["x_m", "y_m", "z_m"]
    t_rel = h["time_s"] - h["time_s"].iloc[0] + (h["time_s"].iloc[1] - h["time_s"].iloc[0])
    row = lambda tq: h.iloc[int(np.argmin(np.abs(t_rel.to_numpy() - tq)))]
    marks = [tq for tq in [0.005, 0.01, 0.02, 0.03, 0.05, 0.1, 0.17] if tq <= t * (1 + 1e-9)]
    return {
        "case": name, "reading": reading, "xi_m": xi, "flight_s": t, "wall_s": wall,
        "porosity_start": float(h["porosity"].iloc[0]),
        "porosity_at": {f"{tq:g}": float(row(tq)["porosity"]) for tq in marks},
        "porosity_end_scipy": float(hull_porosity(sep[xyz].to_numpy(), sep["radius_m"].to_numpy())),
        "porosity_start_scipy": float(hull_porosity(agg[xyz].to_numpy(), agg["radius_m"].to_numpy())),
        "radius_of_gyration_change": float(h["radius_of_gyration_m"].iloc[-1] / h["radius_of_gyration_m"].iloc[0] - 1),
        "creep_speed_m_s_at": {f"{tq:g}": float(row(tq)["creep_speed_m_s"]) for tq in marks},
        "bonds_formed": int(h["bonds_formed"].iloc[-1]), "bonds_broken": int(h["bonds_broken"].iloc[-1]),
        "non_rigid_rms_m": non_rigid_rms(agg[xyz].to_numpy(), sep[xyz].to_numpy(), agg["mass_kg"].to_numpy()),
        "height_start_m": float(h["height_m"].iloc[0]), "height_end_m": float(h["height_m"].iloc[-1]),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--time-s", type=float, default=0.03)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--readings", default="consistent,as-printed")
    ap.add_argument("--xi-m", default="3.2e-9")
    a = ap.parse_args()
    (OUT / "aggregate").mkdir(parents=True, exist_ok=True)
    subprocess.run([str(BIN / "dustball-aggregate"), "--config", str(ROOT / "pipeline.toml"), "--scene", "small",
                    "--run-dir", str(OUT / "aggregate")], check=True, capture_output=True)
    cases = [(r, float(x), a.time_s) for r in a.readings.split(",") for x in a.xi_m.split(",")]
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        results = list(ex.map(lambda c: run_case(*c), cases))
    (OUT / "compression.json").write_text(json.dumps({"cases": results}, indent=1) + "\n")
    marks = list(results[0]["porosity_at"])
    lines = ["| reading | ξ_yield (m) | porosity: start | " + " | ".join(f"{m} s" for m in marks)
             + " | end (scipy) | R_g change | rms non-rigid displacement | bonds formed / broken | creep at end (m/s) | wall (s) |",
             "|" + "---|" * (9 + len(marks))]
    for r in results:
        lines.append(f"| {r['reading']} | {r['xi_m']:g} | {r['porosity_start']:.4f} | "
                     + " | ".join(f"{v:.4f}" for v in r["porosity_at"].values())
                     + f" | {r['porosity_end_scipy']:.4f} | {100 * r['radius_of_gyration_change']:+.2f} % | "
                     f"{1e6 * r['non_rigid_rms_m']:.1f} µm | {r['bonds_formed']} / {r['bonds_broken']} | "
                     f"{list(r['creep_speed_m_s_at'].values())[-1]:.2e} | {r['wall_s']:.0f} |")
    (OUT / "compression.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
