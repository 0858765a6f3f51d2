#!/usr/bin/env python3
"""Issue 18's compression table from finished runs of scripts/compression.py
(or any dustball-entry run of mechanics "dem" from the first step): for each
run directory, porosity at 5, 10, 30, 50, 100 and 170 ms of flight (where
reached), bonds formed and broken, the radius of gyration's change, the rms
non-rigid displacement (best rigid fit between aggregate.parquet and
separated.parquet), the creep at the end, and the first time the coupled
stage's hand-back test would hold (coupling.rigid_creep_speed_m_s = 5e-5 m/s,
the creep not above its value one row before, no bond formed or broken in
the last history row, at most half the contacts yielding), counted after the creep has once exceeded the threshold: when the
`"auto"` mechanics would give the aggregate back to the rigid body's probe.

Usage: python3 scripts/compression_summary.py RUN_DIR... [--label-from-dir]
Prints a Markdown table and writes nothing.
"""
import pathlib
import sys

import numpy as np
import pandas as pd

from rigid_fit import non_rigid_rms

MARKS = [0.005, 0.01, 0.03, 0.05, 0.1, 0.17]


def summary(d):
    d = pathlib.Path(d)
    h = pd.read_parquet(d / "entry_history.parquet")
    dt_row = h["time_s"].iloc[1] - h["time_s"].iloc[0]
    t = (h["time_s"] - h["time_s"].iloc[0] + dt_row).to_numpy()
    at = lambda tq: h.iloc[int(np.argmin(np.abs(t - tq)))] if t[-1] >= tq * (1 - 1e-6) else None
    formed = h["bonds_formed"].diff().fillna(h["bonds_formed"].iloc[0])
    broken = h["bonds_broken"].diff().fillna(h["bonds_broken"].iloc[0])
    # and the creep not above its value one row before (the test since 2026-12-17, fifth session)
    not_growing = h["creep_speed_m_s"].diff().fillna(0.0) <= 0.0
    settled = (h["creep_speed_m_s"] < 5e-5) & not_growing & (formed == 0) & (broken == 0) & (h["yielding_contacts"] <= 0.5 * h["bonds"])
    # the DEM's own start passes the test trivially (it starts from rest): count
    # only after the creep has once exceeded the threshold
    moving = (h["creep_speed_m_s"] >= 5e-5).to_numpy()
    started = np.maximum.accumulate(moving)
    ok = settled.to_numpy() & started
    first = float(t[ok.argmax()]) if ok.any() else None
    rms = None
    if (d / "separated.parquet").exists():
        agg = pd.read_parquet(d / "aggregate.parquet").sort_values("grain_id")
        sep = pd.read_parquet(d / "separated.parquet").sort_values("grain_id")
        if len(agg) == len(sep):
            xyz = ["x_m", "y_m", "z_m"]
            rms = non_rigid_rms(agg[xyz].to_numpy(), sep[xyz].to_numpy(), agg["mass_kg"].to_numpy())
    last = h.iloc[-1]
    return {
        "run": d.name, "grains": int(last["grains_in_domain"]), "flight_s": float(t[-1]),
        "porosity_start": float(h["porosity"].iloc[0]),
        "porosity": {m: (float(at(m)["porosity"]) if at(m) is not None else None) for m in MARKS},
        "formed": int(last["bonds_formed"]), "broken": int(last["bonds_broken"]), "bonds": int(last["bonds"]),
        "rg_change": float(last["radius_of_gyration_m"] / h["radius_of_gyration_m"].iloc[0] - 1),
        "creep_end": float(last["creep_speed_m_s"]), "creep_max": float(h["creep_speed_m_s"].max()),
        "rms": rms, "settled_s": first, "wall_s": float(last["wall_total_s"]),
    }


def main():
    runs = [a for a in sys.argv[1:] if not a.startswith("--")]
    rows = [summary(r) for r in runs]
    head = ("| run | grains | flight (s) | porosity: start | " + " | ".join(f"{1e3 * m:g} ms" for m in MARKS)
            + " | bonds formed / broken | R_g change | rms non-rigid displacement | creep: max / end (mm/s) | hand-back test first holds | wall (s) |")
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    f = lambda v: "–" if v is None else f"{v:.4f}"
    for r in rows:
        print(f"| {r['run']} | {r['grains']} | {r['flight_s']:.4f} | {r['porosity_start']:.4f} | "
              + " | ".join(f(r["porosity"][m]) for m in MARKS)
              + f" | {r['formed']} / {r['broken']} (of {r['bonds']}) | {100 * r['rg_change']:+.2f} % | "
              + ("–" if r["rms"] is None else f"{1e6 * r['rms']:.1f} µm")
              + f" | {1e3 * r['creep_max']:.2f} / {1e3 * r['creep_end']:.2f} | "
              + ("not within the run" if r["settled_s"] is None else f"{1e3 * r['settled_s']:.1f} ms") + f" | {r['wall_s']:.0f} |")


if __name__ == "__main__":
    main()
