#!/usr/bin/env python3
"""Issue 16 item 1: the flow of a spinning rigid body, re-used by orientation
(coupling.flow_reuse_angle_deg) or solved with fewer molecules, against the
reference settings (every solve a new solution of the scene's molecules),
over a stretch of the rigid phase.

The `small` scene's aggregate flies as one rigid body (coupling.mechanics =
"rigid") from --top-m down to --bottom-m. Each case runs dustball-entry into
runs/flow_reuse/<case>/ and reports: flow solutions and re-uses, the flow's
wall time and the run's; the rotation frequency against time (the torque's
error: the rms over the run of its difference from the reference's, relative
to the reference's rms) and at the end; the convective heat input (the
heating's error) and the mean and hottest grain temperature at the end; the
deceleration at the end. The reference is run with several flow seeds: its
seed-to-seed spread is the noise that a cheaper case is measured against.

Usage: python3 scripts/flow_reuse.py [--top-m 160e3] [--bottom-m 140e3]
       [--seeds 2,3,4] [--other-seeds 2] [--jobs 2] [--cases ref,a1,a2.5,a5,m4]
Writes runs/flow_reuse/flow_reuse.json and flow_reuse.md.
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

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release"
OUT = ROOT / "runs" / os.environ.get("DUSTBALL_FLOW_REUSE_DIR", "flow_reuse")
CASES = {
    "ref": ("reference: every solve new", ["coupling.flow_reuse_angle_deg=0"]),
    "a1": ("re-used within 1°", ["coupling.flow_reuse_angle_deg=1"]),
    "a2.5": ("re-used within 2.5° (default)", ["coupling.flow_reuse_angle_deg=2.5"]),
    "a5": ("re-used within 5°", ["coupling.flow_reuse_angle_deg=5"]),
    "m4": ("every solve new, 1/4 of the molecules", ["coupling.flow_reuse_angle_deg=0", "flow.molecules=12500"]),
    "m16": ("every solve new, 1/16 of the molecules", ["coupling.flow_reuse_angle_deg=0", "flow.molecules=3125"]),
}


def run_case(case, seed, a):
    d = OUT / f"{case}-seed{seed}"
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    shutil.copy(OUT / "aggregate" / "aggregate.parquet", d / "aggregate.parquet")
    sets = [f"trajectory.initial_height_m={a.top_m}", f"entry.min_height_m={a.bottom_m}", 'coupling.mechanics="rigid"',
            f"flow.seed={seed}", "entry.snapshot_interval_s=10", *CASES[case][1]]
    args = [str(BIN / "dustball-entry"), "--config", str(ROOT / "pipeline.toml"), "--scene", "small", "--run-dir", str(d), "--quiet"]
    for s in sets:
        args += ["--set", s]
    t0 = time.time()
    out = subprocess.run(args, capture_output=True, text=True, env={**os.environ, "RAYON_NUM_THREADS": "1"})
    if out.returncode != 0:
        raise RuntimeError(f"{d.name}: {out.stderr}")
    wall = time.time() - t0
    h = pd.read_parquet(d / "entry_history.parquet")
    s = json.loads(out.stdout)["coupled"]
    last = h.iloc[-1]
    return {
        "case": case, "seed": seed, "wall_s": wall, "wall_flow_s": float(last["wall_flow_s"]),
        "flow_solutions": int(last["flow_solutions"]), "flow_reuses": int(last["flow_reuses"]),
        "rotation_Hz_end": float(last["rotation_frequency_Hz"]), "temperature_mean_K": float(last["temperature_mean_K"]),
        "temperature_max_K": float(last["temperature_max_K"]), "deceleration_m_s2": float(last["deceleration_m_s2"]),
        "convective_J": float(s["convective_heat_J"]),
        "time_s": h["time_s"].tolist(), "rotation_Hz": h["rotation_frequency_Hz"].tolist(),
    }


def rms_rel(r, ref):
    """The rms over time of a case's rotation frequency minus the reference's,
    relative to the reference's rms (on the reference's times)."""
    f = np.interp(ref["time_s"], r["time_s"], r["rotation_Hz"])
    g = np.asarray(ref["rotation_Hz"])
    return float(np.sqrt(np.mean((f - g) ** 2)) / np.sqrt(np.mean(g ** 2)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--top-m", type=float, default=160e3)
    ap.add_argument("--bottom-m", type=float, default=140e3)
    ap.add_argument("--seeds", default="2,3,4", help="flow seeds of the reference (the other cases run the first)")
    ap.add_argument("--other-seeds", default=None, help="flow seeds of the other cases (default: the reference's first)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cases", default="ref,a1,a2.5,a5,m4")
    a = ap.parse_args()
    (OUT / "aggregate").mkdir(parents=True, exist_ok=True)
    subprocess.run([str(BIN / "dustball-aggregate"), "--config", str(ROOT / "pipeline.toml"), "--scene", "small",
                    "--run-dir", str(OUT / "aggregate")], check=True, capture_output=True)
    seeds = [int(k) for k in a.seeds.split(",")]
    cases = [c for c in a.cases.split(",")]
    other = [int(k) for k in a.other_seeds.split(",")] if a.other_seeds else seeds[:1]
    runs = [(c, k) for c in cases for k in (seeds if c == "ref" else other)]
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        results = list(ex.map(lambda c: run_case(*c, a), runs))
    ref = next(r for r in results if r["case"] == "ref" and r["seed"] == seeds[0])
    for r in results:
        r["rotation_rms_rel"] = rms_rel(r, ref)
        r["convective_rel"] = r["convective_J"] / ref["convective_J"] - 1
        r["temperature_mean_dK"] = r["temperature_mean_K"] - ref["temperature_mean_K"]
        r["temperature_max_dK"] = r["temperature_max_K"] - ref["temperature_max_K"]
    (OUT / "flow_reuse.json").write_text(json.dumps({"top_m": a.top_m, "bottom_m": a.bottom_m, "cases": results}, indent=1) + "\n")
    lines = [f"Rigid `small` aggregate, {a.top_m / 1e3:g} → {a.bottom_m / 1e3:g} km; differences against the reference with flow.seed = {seeds[0]}.", "",
             "| case | seed | flow solutions | re-uses | wall, flow (s) | wall, run (s) | rotation at end (Hz) | rotation rms diff. | convective heat diff. | mean T diff. (K) | hottest T diff. (K) | deceleration (m/s²) |",
             "|" + "---|" * 12]
    for r in results:
        lines.append(f"| {CASES[r['case']][0]} | {r['seed']} | {r['flow_solutions']} | {r['flow_reuses']} | {r['wall_flow_s']:.1f} | "
                     f"{r['wall_s']:.1f} | {r['rotation_Hz_end']:.3f} | {100 * r['rotation_rms_rel']:.2f} % | {100 * r['convective_rel']:+.3f} % | "
                     f"{r['temperature_mean_dK']:+.2f} | {r['temperature_max_dK']:+.2f} | {r['deceleration_m_s2']:.4g} |")
    (OUT / "flow_reuse.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
