#!/usr/bin/env python3
"""Issue 14's breaking-aggregate check of the DEM time step: the `small`
scene's aggregate (396 grains) in the DEM from the first step at a height
where it breaks within about 2 ms, with the default step (implicit dampers,
the normal dissipation of the path, dem.time_step_s = 1e-8) and with the
paper's (explicit, 1e-9 s), over several
flow seeds (flow.seed: the noise of the loads; the same aggregate). Agreement
means: the default's values lie within the reference's seed-to-seed spread.

For every case it runs dustball-entry into runs/dem_step_breakup/<case>/ and
reads the last row of entry_history.parquet: bonds broken and formed,
supercritical collisions, fragments, largest fragment, porosity (of the
largest fragment), radius of gyration.
Usage: python3 scripts/dem_step_breakup.py [--height-m 120e3] [--time-s 2e-3]
       [--seeds 2,3,4,5] [--jobs 2] [--schemes default,reference,partial-rigid]
Writes runs/dem_step_breakup/breakup.json and breakup.md (other --schemes:
breakup_<schemes>.json and .md). "partial-rigid" (issue 19) is the default
step with coupling.mechanics = "partial-rigid"; its table also gives the share
of grain-steps the DEM integrated. DUSTBALL_BREAKUP_DIR=<name> writes under
runs/<name>/ instead.
"""
import argparse
import concurrent.futures as cf
import json
import pathlib
import os
import shutil
import subprocess
import time

import numpy as np
import pandas as pd

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release"
OUT = ROOT / "runs" / os.environ.get("DUSTBALL_BREAKUP_DIR", "dem_step_breakup")
# The schemes below the default were measured with the cold damper sweep and the
# quiet step 1.25e-8 s (the defaults before 2026-12-25's sixteenth session): they
# keep them, ahead of their own settings.
COLD = ["dem.damper_warm_start=false", "dem.quiet_step_factor=1.25"]
SCHEMES = {
    # (since 2026-12-22, eleventh session: 1.25e-8 s while no pair approaches fast, dem.quiet_step_factor)
    # (since 2026-12-22, fifteenth session: also 5e-8 s while every pair creeps, dem.creep_step_factor)
    # (since 2026-12-25, sixteenth session: the damper sweep warm-started, and 2.5e-8 s while no pair approaches fast)
    "default (implicit, path, 1e-8 s)": ['coupling.mechanics="dem"'],
    # the default before the warm start: the cold sweep, 1.25e-8 s while no pair approaches fast
    "cold (implicit, path, 1e-8 s, cold sweep, quiet step 1.25e-8 s)": ['coupling.mechanics="dem"', *COLD],
    # the default before the creep step: 1.25e-8 s while no pair approaches fast, else 1e-8 s
    "nocreep (implicit, path, 1e-8 s, quiet step only)": [*COLD, 'coupling.mechanics="dem"', "dem.creep_step_factor=1"],
    # a middle rung: 2.5e-8 s where no pair approaches faster than ~2 cm/s (the quiet test at 2.5e-8 s)
    "quiet25 (implicit, path, 1e-8 s, quiet step 2.5e-8 s, creep step 5e-8 s)": [*COLD, 'coupling.mechanics="dem"', "dem.quiet_step_factor=2.5"],
    # the default before the quiet step: every step 1e-8 s
    "fixed (implicit, path, 1e-8 s, no quiet step)": [*COLD, 'coupling.mechanics="dem"', "dem.quiet_step_factor=1"],
    "reference (explicit, 1e-9 s)": [*COLD, 'coupling.mechanics="dem"', 'dem.friction_integration="explicit"', "dem.quiet_step_factor=1", "dem.time_step_s=1e-9",
                                     "coupling.dem_steps_per_transient_step=5000"],
    # the default scheme at the paper's step: what the step alone changes
    "fine (implicit, path, 1e-9 s)": [*COLD, 'coupling.mechanics="dem"', "dem.quiet_step_factor=1", "dem.time_step_s=1e-9", "coupling.dem_steps_per_transient_step=5000"],
    "half (implicit, path, 5e-9 s)": [*COLD, 'coupling.mechanics="dem"', "dem.quiet_step_factor=1", "dem.time_step_s=5e-9", "coupling.dem_steps_per_transient_step=1000"],
    # the paper's explicit dampers at 2e-9 s: is the deficit the step's or the implicit dampers'?
    "explicit2 (explicit, 2e-9 s)": [*COLD, 'coupling.mechanics="dem"', 'dem.friction_integration="explicit"', "dem.quiet_step_factor=1", "dem.time_step_s=2e-9",
                                     "coupling.dem_steps_per_transient_step=2500"],
    # the default step with a symmetric Gauss–Seidel damper sweep (forward, then reverse)
    "sgs (implicit, path, 2 damper sweeps, 1e-8 s)": [*COLD, 'coupling.mechanics="dem"', "dem.damper_sweeps=2"],
    "sgs4 (implicit, path, 4 damper sweeps, 1e-8 s)": [*COLD, 'coupling.mechanics="dem"', "dem.damper_sweeps=4"],
    "sgs2 (implicit, path, 2 damper sweeps, 2e-8 s)": [*COLD, 'coupling.mechanics="dem"', "dem.damper_sweeps=2", "dem.quiet_step_factor=1", "dem.time_step_s=2e-8",
                                                        "coupling.dem_steps_per_transient_step=250"],
    # is the 2e-8 s deficit the sweeps' convergence (the coupling dt η/m doubles)?
    "sgs4at2 (implicit, path, 4 damper sweeps, 2e-8 s)": [*COLD, 'coupling.mechanics="dem"', "dem.damper_sweeps=4", "dem.quiet_step_factor=1", "dem.time_step_s=2e-8",
                                                           "coupling.dem_steps_per_transient_step=250"],
    "sgs8at2 (implicit, path, 8 damper sweeps, 2e-8 s)": [*COLD, 'coupling.mechanics="dem"', "dem.damper_sweeps=8", "dem.quiet_step_factor=1", "dem.time_step_s=2e-8",
                                                           "coupling.dem_steps_per_transient_step=250"],
    # issue 16: the flow's noise in the DEM phase (a quarter of the scene's molecules per solution)
    "m4 (implicit, path, 1e-8 s, 1/4 of the molecules)": [*COLD, 'coupling.mechanics="dem"', "flow.molecules=12500"],
    # one sweep between the default step and 2e-8 s (issue 14, eleventh session: an adaptive step?)
    "fwd125 (implicit, path, 1 damper sweep, 1.25e-8 s)": [*COLD, 'coupling.mechanics="dem"', "dem.quiet_step_factor=1", "dem.time_step_s=1.25e-8",
                                                            "coupling.dem_steps_per_transient_step=400"],
    "fwd15 (implicit, path, 1 damper sweep, 1.5e-8 s)": [*COLD, 'coupling.mechanics="dem"', "dem.quiet_step_factor=1", "dem.time_step_s=1.5e-8",
                                                          "coupling.dem_steps_per_transient_step=333"],
    "fwd2 (implicit, path, 1 damper sweep, 2e-8 s)": [*COLD, 'coupling.mechanics="dem"', "dem.quiet_step_factor=1", "dem.time_step_s=2e-8", "coupling.dem_steps_per_transient_step=250"],
    # the default before the path dissipation (issue 14, fifth session)
    "predicted (implicit, predicted, 5e-9 s)": [*COLD, 'coupling.mechanics="dem"', 'dem.normal_dissipation="predicted"', "dem.quiet_step_factor=1", "dem.time_step_s=5e-9",
                                                "coupling.dem_steps_per_transient_step=1000"],
    # issue 16 (sixteenth session): the damper sweep started from the last step's impulses
    "warm (implicit, path, 1e-8 s, warm-started sweep, quiet step 1.25e-8 s)": ['coupling.mechanics="dem"', "dem.damper_warm_start=true", "dem.quiet_step_factor=1.25"],
    "warm25 (implicit, path, warm-started sweep, quiet step 2.5e-8 s)": ['coupling.mechanics="dem"', "dem.damper_warm_start=true", "dem.quiet_step_factor=2.5"],
    "warm4 (implicit, path, warm-started sweep, quiet step 4e-8 s)": ['coupling.mechanics="dem"', "dem.damper_warm_start=true", "dem.quiet_step_factor=4"],
    "warm3 (implicit, path, warm-started sweep, quiet step 3e-8 s)": ['coupling.mechanics="dem"', "dem.damper_warm_start=true", "dem.quiet_step_factor=3"],
    "warm2 (implicit, path, warm-started sweep, 2e-8 s)": ['coupling.mechanics="dem"', "dem.damper_warm_start=true", "dem.quiet_step_factor=1", "dem.time_step_s=2e-8",
                                                            "coupling.dem_steps_per_transient_step=250"],
    # issue 16, 2026-12-25 (seventeenth session): the quiet and creep steps' test leaves out pairs apart that cannot touch within the transient step
    "gap (implicit, path, warm-started sweep, gap-aware quiet test)": ['coupling.mechanics="dem"', "dem.quiet_gap_test=true"],
    "nogap (implicit, path, warm-started sweep, every approaching pair in the quiet test)": ['coupling.mechanics="dem"', "dem.quiet_gap_test=false"],
    # issue 16, 2026-12-25 (eighteenth session): the creep step longer with the warm-started sweep
    "creep7 (implicit, path, warm-started sweep, creep step 7e-8 s)": ['coupling.mechanics="dem"', "dem.creep_step_factor=7"],
    "creep10 (implicit, path, warm-started sweep, creep step 1e-7 s)": ['coupling.mechanics="dem"', "dem.creep_step_factor=10"],
    "creep14 (implicit, path, warm-started sweep, creep step 1.4e-7 s)": ['coupling.mechanics="dem"', "dem.creep_step_factor=14"],
    "creep5 (implicit, path, warm-started sweep, creep step 5e-8 s)": ['coupling.mechanics="dem"', "dem.creep_step_factor=5"],
    # issue 16, 2026-12-25 (nineteenth session): the step chosen again in windows of the transient step
    "win0 (implicit, path, warm-started sweep, one choice of step per transient step)": ['coupling.mechanics="dem"', "dem.step_choice_window_s=0"],
    "win1 (implicit, path, warm-started sweep, the step chosen per 1 µs)": ['coupling.mechanics="dem"', "dem.step_choice_window_s=1e-6"],
    "win05 (implicit, path, warm-started sweep, the step chosen per 0.5 µs)": ['coupling.mechanics="dem"', "dem.step_choice_window_s=5e-7"],
    "win025 (implicit, path, warm-started sweep, the step chosen per 0.25 µs)": ['coupling.mechanics="dem"', "dem.step_choice_window_s=2.5e-7"],
    # issue 16, 2026-12-25 (twentieth session): the pairs a long step cannot resolve, with their grains' other
    # pairs, in substeps (dem.local_step_max_grains; the small aggregate has 396 grains; the default 2000
    # takes in all of it, as local400); the schemes above it run without (as they were measured)
    "local40 (implicit, path, warm-started sweep, local stepping of at most 40 grains)": ['coupling.mechanics="dem"', "dem.local_step_max_grains=40"],
    "local100 (implicit, path, warm-started sweep, local stepping of at most 100 grains)": ['coupling.mechanics="dem"', "dem.local_step_max_grains=100"],
    "local400 (implicit, path, warm-started sweep, local stepping of every grain)": ['coupling.mechanics="dem"', "dem.local_step_max_grains=400"],
    # issue 16, 2026-12-25 (twenty-first session): with the fast pairs in substeps the long step is held by the
    # bonded contact's stability, not the collision test: longer creep steps (the 0.5 µs windows round them:
    # 16 -> 4 steps of 1.25e-7 s, 20 -> 3 of 1.67e-7 s, 25 -> 2 of 2.5e-7 s; 20 with 1 µs windows -> 5 of 2e-7 s)
    "lc16 (local stepping, creep step 1.25e-7 s)": ['coupling.mechanics="dem"', "dem.creep_step_factor=16"],
    "lc20 (local stepping, creep step 1.67e-7 s)": ['coupling.mechanics="dem"', "dem.creep_step_factor=20"],
    "lc20w1 (local stepping, creep step 2e-7 s, 1 µs windows)": ['coupling.mechanics="dem"', "dem.creep_step_factor=20", "dem.step_choice_window_s=1e-6"],
    "lc25 (local stepping, creep step 2.5e-7 s)": ['coupling.mechanics="dem"', "dem.creep_step_factor=25"],
    # issue 16, 2026-12-25 (twenty-second session): the substeps' dampers implicit (backward Euler per pair
    # in a sweep over the set's pairs), the substeps up to dem.local_implicit_substep_s instead of 1e-9 s
    "lex (local stepping, the paper's explicit scheme in substeps of 1e-9 s: the default before)": ['coupling.mechanics="dem"', 'dem.local_substep_friction="explicit"'],
    "lis5 (local stepping, implicit dampers in substeps of 5e-9 s)": ['coupling.mechanics="dem"', 'dem.local_substep_friction="implicit"'],
    "lis25 (local stepping, implicit dampers in substeps of 2.5e-9 s)": ['coupling.mechanics="dem"', 'dem.local_substep_friction="implicit"', "dem.local_implicit_substep_s=2.5e-9"],
    "lis10 (local stepping, implicit dampers in substeps of 1e-8 s)": ['coupling.mechanics="dem"', 'dem.local_substep_friction="implicit"', "dem.local_implicit_substep_s=1e-8"],
    # issue 19: settled, isolated fragments as rigid bodies, lone grains ballistic
    "partial-rigid (implicit, path, 1e-8 s)": [*COLD, 'coupling.mechanics="partial-rigid"'],
    # only its lone grains leave the DEM (exact): no rigid clusters
    # partial-rigid with the defaults of 2026-12-25 (the warm start leaves out the pairs on a clump's grain)
    "prwarm (partial-rigid, warm-started sweep, quiet step 2.5e-8 s)": ['coupling.mechanics="partial-rigid"'],
    "ballistic-only (partial-rigid, no clusters, 1e-8 s)": [*COLD, 'coupling.mechanics="partial-rigid"', "coupling.partial_rigid_clusters=false"],
}
# the schemes measured before local stepping (2026-12-25's twentieth session) keep it off
for _name in list(SCHEMES)[: [n.split(" ")[0] for n in SCHEMES].index("local40")]:
    if not _name.startswith("default"):
        SCHEMES[_name] = [*SCHEMES[_name], "dem.local_step_max_grains=0"]
SHORT = {name.split(" ")[0]: name for name in SCHEMES}
COLS = ["bonds_broken", "bonds_formed", "supercritical_collisions", "fragments", "largest_fragment_grains", "porosity",
        "radius_of_gyration_m"]


def run_case(scheme, seed, a):
    d = OUT / f"{scheme.split(' ')[0]}-seed{seed}"
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    shutil.copy(OUT / "aggregate" / "aggregate.parquet", d / "aggregate.parquet")
    sets = [f"trajectory.initial_height_m={a.height_m}", f"entry.max_dem_time_s={a.time_s}",
            f"entry.min_height_m={a.height_m - 500}", "entry.porosity_interval_s=5e-4", f"flow.seed={seed}",
            *SCHEMES[scheme]]
    args = [str(BIN / "dustball-entry"), "--config", str(ROOT / "pipeline.toml"), "--scene", "small", "--run-dir", str(d), "--quiet"]
    for s in sets:
        args += ["--set", s]
    t0 = time.time()
    out = subprocess.run(args, capture_output=True, text=True, env={**os.environ, "RAYON_NUM_THREADS": "1"})
    if out.returncode != 0:
        raise RuntimeError(f"{d.name}: {out.stderr}")
    h = pd.read_parquet(d / "entry_history.parquet")
    last = h.iloc[-1]
    r = {"scheme": scheme, "seed": seed, "wall_s": time.time() - t0, "dem_rows": int((~h["rigid"]).sum())}
    r.update({c: float(last[c]) for c in COLS})
    # the share of the DEM's flight taken at each step (dem_step_s, since the fifteenth session)
    if "dem_step_s" in h:
        dem = h[~h["rigid"]]
        r["dem_step_share"] = {f"{k:.3g}": float(v) for k, v in dem["dem_step_s"].value_counts(normalize=True).items()}
    # the share of grain-steps the DEM integrated (1 without partial-rigid)
    # the DEM's mean step over the DEM phase (dem_steps, since the nineteenth session)
    if "dem_steps" in h and int(last["dem_steps"]) > 0:
        r["dem_steps"] = int(last["dem_steps"])
        flight = np.diff(np.r_[0.0, h["time_s"].to_numpy()])[~h["rigid"].to_numpy()].sum()
        r["mean_step_s"] = float(flight / r["dem_steps"])
    r["dem_grain_fraction"] = float(h["dem_grains"].sum() / h["grains_in_domain"].sum()) if "dem_grains" in h else 1.0
    r["radius_of_gyration_change"] = float(last["radius_of_gyration_m"] / h["radius_of_gyration_m"].iloc[0] - 1)
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--height-m", type=float, default=120e3)
    ap.add_argument("--time-s", type=float, default=2e-3)
    ap.add_argument("--seeds", default="2,3,4,5")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--schemes", default="default,reference", help="of " + ",".join(SHORT))
    a = ap.parse_args()
    (OUT / "aggregate").mkdir(parents=True, exist_ok=True)
    subprocess.run([str(BIN / "dustball-aggregate"), "--config", str(ROOT / "pipeline.toml"), "--scene", "small",
                    "--run-dir", str(OUT / "aggregate")], check=True, capture_output=True)
    schemes = [SHORT[s] for s in a.schemes.split(",")]
    cases = [(s, int(k)) for s in schemes for k in a.seeds.split(",")]
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        results = list(ex.map(lambda c: run_case(*c, a), cases))
    name = "breakup" if a.schemes == "default,reference" else "breakup_" + a.schemes.replace(",", "_")
    (OUT / f"{name}.json").write_text(json.dumps({"height_m": a.height_m, "time_s": a.time_s, "cases": results}, indent=1) + "\n")
    show = COLS[:5] + ["porosity", "radius_of_gyration_change"]
    lines = ["| scheme | seed | " + " | ".join(show) + " | DEM grain-steps | wall (s) |", "|" + "---|" * (len(show) + 4)]
    for r in results:
        lines.append(f"| {r['scheme']} | {r['seed']} | " + " | ".join(
            f"{r[c]:.0f}" if c in COLS[:5] else f"{r[c]:.4f}" if c == "porosity" else f"{100 * r[c]:+.2f} %" for c in show)
            + f" | {100 * r['dem_grain_fraction']:.3f} % | {r['wall_s']:.0f} |")
    for s in schemes:
        rs = [r for r in results if r["scheme"] == s]
        lines.append(f"| {s}: mean ± std | | " + " | ".join(
            f"{np.mean([r[c] for r in rs]):.4g} ± {np.std([r[c] for r in rs], ddof=1):.2g}" for c in show) + " | | |")
    (OUT / f"{name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
