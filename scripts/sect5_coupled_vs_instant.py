#!/usr/bin/env python3
"""Issue 16, Sect. 5 with the coupled hand-over beside the instant break-up,
on the `breakup` scene (the `small` aggregate, 396 grains, from 120 km): what
the coupled stage changes in the observables.

- coupled: `dustball-entry --scene breakup` (the DEM through the break-up,
  6 ms, then every grain handed over where and as the DEM left it), once per
  flow seed (the loads' noise is the coupled run's only randomness);
- instant: the same aggregate with `entry.mode = "instant-breakup"` (every
  grain released at once at 120 km, with the aggregate's velocity);
- then `dustball-ablate` for each heat of ablation L of the paper's Fig. 7
  (3.5e6, 13.7e6, 25e6 J/kg) on each, and the products' figures read back:
  light-curve onset (first height brighter than +10 and +7 mag), peak height
  and magnitude, the lag behind the constant-speed path of the Sect. 5.3
  reference height (102 km) at 97 and 90.5 km, the wake length (95 % of the light) at the
  Sect. 5 trail heights, and the light-curve duration.

Usage: python3 scripts/sect5_coupled_vs_instant.py [--seeds 2,3,4,5]
Writes runs/sect5_breakup/sect5.json and sect5.md, and sect5_lightcurves.png
(`dustball-tools lightcurves`, first seed against instant). About 25 s per
coupled seed on 2 cores; the rest takes seconds.
"""
import argparse
import json
import pathlib
import shutil
import subprocess

import numpy as np
import pandas as pd

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release"
OUT = ROOT / "runs" / "sect5_breakup"
HEATS = [3.5e6, 13.7e6, 25e6]
# the lag behind a constant-speed path fitted at products.deceleration_reference_height_m
# (102 km, Sect. 5.3: zero there by construction), read where the trail heights lie below it
LAG_HEIGHTS_M = [97.0e3, 90.5e3]
WAKE_HEIGHTS_M = [107.5e3, 97.0e3, 90.5e3]


def run(args, cwd=ROOT):
    r = subprocess.run(args, cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, args))} failed ({r.returncode}):\n{r.stderr[-2000:]}")
    return r.stdout


def stage(name, run_dir, *sets):
    cmd = [BIN / name, "--config", ROOT / "pipeline.toml", "--scene", "breakup", "--run-dir", run_dir]
    for s in sets:
        cmd += ["--set", s]
    return run(cmd)


def at_height(df, column, h):
    """`column` where the (descending) height first passes h; NaN if it never does."""
    d = df.sort_values("time_s")
    below = np.nonzero(d["height_m"].to_numpy() <= h)[0]
    if len(below) == 0 or below[0] == 0:
        return float("nan")
    k = below[0]
    h0, h1 = d["height_m"].iloc[k - 1], d["height_m"].iloc[k]
    y0, y1 = d[column].iloc[k - 1], d[column].iloc[k]
    return float(y0 + (y1 - y0) * (h0 - h) / (h0 - h1))


def observables(run_dir):
    lc = pd.read_parquet(run_dir / "lightcurve.parquet").sort_values("time_s")
    lag = pd.read_parquet(run_dir / "deceleration.parquet")
    wake = pd.read_parquet(run_dir / "wake.parquet")
    bright = lc[lc["abs_mag"] <= 10.0]
    out = {
        "onset_10mag_km": float(bright["height_m"].max() / 1e3) if len(bright) else float("nan"),
        "onset_7mag_km": float(lc[lc["abs_mag"] <= 7.0]["height_m"].max() / 1e3) if (lc["abs_mag"] <= 7.0).any() else float("nan"),
        "peak_height_km": float(lc.loc[lc["abs_mag"].idxmin(), "height_m"] / 1e3),
        "peak_abs_mag": float(lc["abs_mag"].min()),
        "luminous_s": float(bright["time_s"].max() - bright["time_s"].min()) if len(bright) else 0.0,
    }
    for h in LAG_HEIGHTS_M:
        out[f"lag_at_{h / 1e3:g}km_m"] = at_height(lag, "lag_m", h)
    for h in WAKE_HEIGHTS_M:
        out[f"wake_at_{h / 1e3:g}km_m"] = at_height(wake, "wake_length_m", h)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="2,3,4,5")
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    if OUT.exists():
        shutil.rmtree(OUT)
    OUT.mkdir(parents=True)
    agg = OUT / "aggregate"
    agg.mkdir()
    stage("dustball-aggregate", agg)
    entries = {}
    for seed in seeds:
        d = OUT / f"coupled_seed{seed}"
        d.mkdir()
        shutil.copy(agg / "aggregate.parquet", d)
        summary = json.loads(stage("dustball-entry", d, f"flow.seed={seed}"))
        h = pd.read_parquet(d / "entry_history.parquet").iloc[-1]
        entries[d.name] = {
            "bonds_broken": int(h["bonds_broken"]),
            "fragments": int(h["fragments"]),
            "largest_fragment_grains": int(h["largest_fragment_grains"]),
            "hand_over_height_km": float(h["height_m"] / 1e3),
            "wall_total_s": float(h["wall_total_s"]),
            "mean_temperature_K": float(h["temperature_mean_K"]),
        }
    d = OUT / "instant"
    d.mkdir()
    shutil.copy(agg / "aggregate.parquet", d)
    stage("dustball-entry", d, 'entry.mode="instant-breakup"')
    rows = []
    for name in [f"coupled_seed{s}" for s in seeds] + ["instant"]:
        for heat in HEATS:
            d = OUT / f"{name}_L{heat:.3g}"
            d.mkdir()
            for f in ("aggregate.parquet", "separated.parquet"):
                shutil.copy(OUT / name / f, d)
            stage("dustball-ablate", d, f"ablation.heat_of_ablation_J_kg={heat}")
            rows.append({"run": name, "mode": "instant" if name == "instant" else "coupled", "L_J_kg": heat, **observables(d)})
    df = pd.DataFrame(rows)
    cols = [c for c in df.columns if c not in ("run", "mode", "L_J_kg")]
    table = []
    for heat in HEATS:
        c = df[(df["mode"] == "coupled") & (df["L_J_kg"] == heat)]
        i = df[(df["mode"] == "instant") & (df["L_J_kg"] == heat)].iloc[0]
        table.append({"L_J_kg": heat, "instant": {k: float(i[k]) for k in cols},
                      "coupled_mean": {k: float(c[k].mean()) for k in cols},
                      "coupled_std": {k: float(c[k].std(ddof=1)) if len(c) > 1 else 0.0 for k in cols}})
    (OUT / "sect5.json").write_text(json.dumps({"seeds": seeds, "entries": entries, "table": table, "rows": rows}, indent=1))
    lines = ["| L (J/kg) | run | " + " | ".join(cols) + " |", "|---|---|" + "---|" * len(cols)]
    for t in table:
        lines.append(f"| {t['L_J_kg']:.3g} | instant | " + " | ".join(f"{t['instant'][k]:.4g}" for k in cols) + " |")
        lines.append(f"| {t['L_J_kg']:.3g} | coupled ({len(seeds)} seeds) | "
                     + " | ".join(f"{t['coupled_mean'][k]:.4g} ± {t['coupled_std'][k]:.2g}" for k in cols) + " |")
    (OUT / "sect5.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(json.dumps(entries, indent=1))
    first = f"coupled_seed{seeds[0]}"
    runs = [str(OUT / f"{n}_L{h:.3g}") for h in HEATS for n in (first, "instant")]
    labels = [f"{m} L={h:.3g}" for h in HEATS for m in ("coupled", "instant")]
    run([BIN / "dustball-tools", "lightcurves", "--runs", ",".join(runs), "--labels", ",".join(labels), "--out", OUT / "sect5_lightcurves.png"])


if __name__ == "__main__":
    main()
