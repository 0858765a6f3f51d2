"""The coupled stage's mass balance, checked in a way that can fail.

`mass_balance_error` in the summary holds by construction (the thermal network
subtracts what it adds). Here each grain's mass in separated.parquet is
compared with its initial mass in aggregate.parquet minus the ablation rate of
Eqs. 16-19, written out below from the Table 1 constants (not the code's), and
integrated over the grain's recorded temperature history the way docs/model.md
says the heat step does it (backward Euler: the step's mass loss is
dt · 4π r² Φ(T) with T at the step's end and r at its start).

A rigid flight 108 -> 104 km that ablates about half the mass, with the heat
step equal to the 1 ms transient step and a snapshot at every step.
"""
import glob
import json

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT, stage

KB, AMU, P0 = 1.380649e-23, 1.66053906660e-27, 101325.0
# Table 1 (pipeline.toml [material])
PSI, MU, TB, L, RHO = 0.5, 23.0 * AMU, 2100.0, 3.5e6, 3000.0
SETS = [
    "aggregate.mass_kg=5e-8", "aggregate.porosity_tolerance=0.05", "trajectory.initial_height_m=108e3",
    "entry.breakup_height_m=104e3", "entry.min_height_m=104e3", "flow.molecules=20000", "flow.batches=8",
    "radiation.rays_per_grain=400", "entry.snapshot_interval_s=1e-4", "entry.checkpoint_interval_s=0",
    "thermal.step_s=1e-3", 'coupling.mechanics="rigid"',
]


def phi(t):
    """Eq. 19: Langmuir evaporation with the Clausius-Clapeyron vapour pressure (kg m^-2 s^-1)."""
    return PSI * P0 * np.exp(L * MU / (KB * TB) - L * MU / (KB * t)) * np.sqrt(MU / (2 * np.pi * KB * t))


@pytest.fixture(scope="module")
def ablating_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("ablating")
    args = ["--config", ROOT / "pipeline.toml", "--run-dir", run]
    for s in SETS:
        args += ["--set", s]
    stage("dustball-aggregate", *args)
    summary = json.loads(stage("dustball-entry", *args, "--quiet").stdout)
    return run, summary


def test_every_grain_loses_what_its_temperatures_ablate(ablating_run):
    run, summary = ablating_run
    agg = pd.read_parquet(run / "aggregate.parquet").set_index("grain_id")
    sep = pd.read_parquet(run / "separated.parquet").set_index("grain_id")
    snaps = pd.concat([pd.read_parquet(f) for f in sorted(glob.glob(str(run / "snapshots" / "*.parquet")))])
    assert summary["coupled"]["transient_steps"] == snaps["time_s"].nunique()
    lost_total = 0.0
    worst = 0.0
    for gid, g in snaps.groupby("grain_id"):
        g = g.sort_values("time_s")
        t = np.concatenate([[0.0], g["time_s"].to_numpy()])
        temp = g["temperature_K"].to_numpy()
        m = agg.loc[gid, "mass_kg"]
        for k in range(len(temp)):
            r = (3 * m / (4 * np.pi * RHO)) ** (1 / 3)
            m -= min((t[k + 1] - t[k]) * 4 * np.pi * r * r * phi(temp[k]), m)
        expected = agg.loc[gid, "mass_kg"] - m
        lost = agg.loc[gid, "mass_kg"] - sep.loc[gid, "mass_kg"]
        lost_total += lost
        if expected > 1e-6 * agg.loc[gid, "mass_kg"]:
            worst = max(worst, abs(lost / expected - 1))
    assert set(sep.index) == set(agg.index)
    # a real test: about half of the mass is gone
    assert 0.2 < lost_total / agg["mass_kg"].sum() < 0.9, lost_total / agg["mass_kg"].sum()
    assert worst < 1e-9, worst
    # and the stage's own totals say the same
    assert abs(summary["coupled"]["mass_ablated_kg"] / lost_total - 1) < 1e-9
    hist = pd.read_parquet(run / "entry_history.parquet")
    assert abs(hist["mass_lost_kg"].iloc[-1] / lost_total - 1) < 1e-9
