#!/usr/bin/env python3
"""The schemes of a scripts/dem_step_breakup.py result file against the
reference (the paper's explicit scheme at 1e-9 s, the eight flow seeds 2-9 of
docs/data/dem_step_breakup_path_1e8*.json): per column the mean ± the
seed-to-seed standard deviation and, in brackets, the difference from the
reference, mean ± standard error over the seeds; the bonds broken against the
file's first scheme, seed by seed; the share of transient steps at 5e-8 s or
longer (and at the longest step; with windows, dem.step_choice_window_s, the
shortest step of each transient step); the mean DEM step (from the history's
dem_steps); the wall time per case.
Usage: python3 scripts/breakup_against_reference.py runs/dem_step_breakup/breakup_<schemes>.json
"""
import json
import sys

import numpy as np

ref = {}
for f in ["docs/data/dem_step_breakup_path_1e8.json", "docs/data/dem_step_breakup_path_1e8_seeds6to9.json"]:
    ref.update({c["seed"]: c for c in json.load(open(f))["cases"] if c["scheme"].startswith("reference")})
assert sorted(ref) == list(range(2, 10)), f"the reference's seeds: {sorted(ref)}"
cases = json.load(open(sys.argv[1]))["cases"]
schemes = list(dict.fromkeys(c["scheme"] for c in cases))
base = {c["seed"]: c for c in cases if c["scheme"] == schemes[0]}
cols = ["bonds_broken", "bonds_formed", "fragments", "largest_fragment_grains", "porosity"]
print("| scheme | " + " | ".join(f"{c} (− ref)" for c in cols) + " | bonds broken − first scheme | share of transient steps at 5e-8 s or longer (at the longest) | mean DEM step (s) | wall per case (s) |")
print("|---|" + "---|" * (len(cols) + 4))
for s in schemes:
    rs = [c for c in cases if c["scheme"] == s]
    cells = []
    for col in cols:
        v = np.array([r[col] for r in rs])
        d = np.array([r[col] - ref[r["seed"]][col] for r in rs])
        f = "{:.4f}" if col == "porosity" else "{:.1f}"
        cells.append(f"{f.format(v.mean())} ± {f.format(v.std(ddof=1))} ({d.mean():+.3g} ± {d.std(ddof=1)/np.sqrt(len(d)):.2g})")
    db = np.array([r["bonds_broken"] - base[r["seed"]]["bonds_broken"] for r in rs])
    share = np.mean([sum(v for k, v in r["dem_step_share"].items() if float(k) > 4e-8) for r in rs])
    longest = np.mean([max(r["dem_step_share"].items(), key=lambda kv: float(kv[0]))[1] for r in rs])
    w = np.mean([r["wall_s"] for r in rs])
    # (the runs before the history's dem_steps column have no mean step)
    mean_step = f"{np.mean([r['mean_step_s'] for r in rs]):.3g}" if all("mean_step_s" in r for r in rs) else "–"
    print(f"| {s.split(' ')[0]} | " + " | ".join(cells) + f" | {db.mean():+.2f} ± {db.std(ddof=1)/np.sqrt(len(db)):.2g} | {100*share:.0f} % ({100*longest:.0f} %) | {mean_step} | {w:.1f} |")
