"""The coupled entry stage's artifacts (entry_history.parquet, snapshots/)
load in pandas and polars with the schema's dtypes, and their physics is
consistent: mass bookkeeping, heights falling, every grain handed over once."""
import glob

import numpy as np
import pandas as pd
import polars as pl

F64, U32 = "float64", "uint32"
HISTORY = {
    "time_s": F64, "height_m": F64, "speed_m_s": F64, "density_kg_m3": F64, "x_m": F64, "y_m": F64, "z_m": F64,
    "deceleration_m_s2": F64, "porosity": F64, "radius_of_gyration_m": F64, "creep_speed_m_s": F64, "bonds": U32, "bonds_formed": U32, "bonds_broken": U32,
    "supercritical_collisions": U32, "yielding_contacts": U32, "largest_fragment_grains": U32, "fragments": U32,
    "grains_in_domain": U32, "rotation_frequency_Hz": F64, "temperature_min_K": F64, "temperature_mean_K": F64,
    "temperature_max_K": F64, "mass_lost_kg": F64, "rigid": "bool", "dem_grains": U32,
    "rigid_clusters": U32, "ballistic_grains": U32, "dem_step_s": F64, "dem_step_retries": U32, "dem_steps": U32, "dem_local_grains": U32, "flow_solutions": U32, "flow_rescalings": U32, "flow_reuses": U32,
    "view_factor_solutions": U32, "wall_flow_s": F64, "wall_view_factors_s": F64, "wall_dem_s": F64,
    "wall_rigid_s": F64, "wall_heat_s": F64, "wall_loads_s": F64, "wall_bookkeeping_s": F64, "wall_output_s": F64, "wall_total_s": F64,
}
SNAPSHOT = {
    "grain_id": U32, "time_s": F64, "height_m": F64, "x_m": F64, "y_m": F64, "z_m": F64, "vx_m_s": F64,
    "vy_m_s": F64, "vz_m_s": F64, "wx_rad_s": F64, "wy_rad_s": F64, "wz_rad_s": F64, "temperature_K": F64,
    "mass_kg": F64, "radius_m": F64, "fragment_id": U32,
}


def test_history_loads_and_is_physical(small_run):
    df = pd.read_parquet(small_run / "entry_history.parquet")
    assert {c: str(t) for c, t in df.dtypes.items()} == HISTORY
    assert len(df) > 10
    # the stage timer's parts add up to its total (every stage is stamped)
    parts = df[[c for c in HISTORY if c.startswith("wall_") and c != "wall_total_s"]].sum(axis=1)
    assert ((parts - df.wall_total_s).abs() <= 1e-6 * df.wall_total_s + 1e-9).all()
    assert np.isfinite(df.select_dtypes("number").to_numpy(dtype=float)).all()
    assert pl.read_parquet(small_run / "entry_history.parquet").height == len(df)
    assert (np.diff(df["time_s"]) > 0).all()
    assert (np.diff(df["height_m"]) < 0).all()
    assert (np.diff(df["mass_lost_kg"]) >= 0).all()
    # (a mass-weighted mean of equal temperatures may differ from them in the last bit)
    assert (df["temperature_min_K"] <= df["temperature_mean_K"] * (1 + 1e-12)).all()
    assert (df["temperature_mean_K"] <= df["temperature_max_K"] * (1 + 1e-12)).all()
    assert (np.diff(df["grains_in_domain"].astype(int)) <= 0).all()
    # every grain is carried by one model: the DEM, a rigid body or a ballistic flight
    rigid = df[df.rigid]
    assert (rigid.rigid_clusters == 1).all() and (rigid.dem_grains == 0).all() and (rigid.ballistic_grains == 0).all()
    dem = df[~df.rigid]
    assert (dem.dem_grains + dem.ballistic_grains <= dem.grains_in_domain).all()
    assert ((dem.rigid_clusters > 0) | (dem.dem_grains + dem.ballistic_grains == dem.grains_in_domain)).all()
    # the DEM's step: 0 in the rigid phase; in the DEM phase dem.time_step_s times 1, the quiet
    # or the creep step factor and its halvings (1e-8, 2.5e-8, 5e-8, 1e-7 s by default; 1.25e-8 s
    # the quiet step before 2026-12-25); the retries only grow
    assert (rigid.dem_step_s == 0).all()
    stepped = dem.dem_step_s.map(lambda s: any(abs(s / f - 1) < 1e-9 for f in (1e-8, 1.25e-8, 2.5e-8, 5e-8, 1e-7)))
    assert (stepped | ((dem.dem_step_s == 0) & (dem.dem_grains == 0))).all()
    assert (np.diff(df["dem_step_retries"].astype(int)) >= 0).all()
    assert (np.diff(df["dem_steps"].astype(int)) >= 0).all()
    # a transient step's DEM steps, at its shortest step (dem_step_s), cover at most its flight
    # (all of it with one choice of step per transient step, dem.step_choice_window_s = 0)
    steps, t = df["dem_steps"].astype(int).to_numpy(), df["time_s"].to_numpy()
    for i in range(1, len(df)):
        if df["dem_step_s"].iloc[i] > 0 and not df["rigid"].iloc[i - 1]:
            n = steps[i] - steps[i - 1]
            assert n >= 1
            assert n * df["dem_step_s"].iloc[i] <= (t[i] - t[i - 1]) * (1 + 1e-9)
    # the grains in substeps (dem.local_step_max_grains): none in the rigid phase, never more than the domain's
    assert (rigid.dem_local_grains == 0).all()
    assert (df["dem_local_grains"].astype(int) <= df["grains_in_domain"].astype(int)).all()
    # the wall times are cumulative
    for c in [c for c in df.columns if c.startswith("wall_")]:
        assert (np.diff(df[c]) >= 0).all(), c


def test_mass_is_conserved_across_the_hand_over(small_run):
    agg = pd.read_parquet(small_run / "aggregate.parquet")
    sep = pd.read_parquet(small_run / "separated.parquet")
    hist = pd.read_parquet(small_run / "entry_history.parquet")
    assert sorted(sep["grain_id"]) == sorted(agg["grain_id"])  # every grain once
    lost = hist["mass_lost_kg"].iloc[-1]
    assert abs(agg["mass_kg"].sum() - sep["mass_kg"].sum() - lost) <= 1e-12 * agg["mass_kg"].sum()
    assert (sep["release_time_s"] <= hist["time_s"].iloc[-1] + 1e-12).all()


def test_snapshots_load(small_run):
    files = sorted(glob.glob(str(small_run / "snapshots" / "snapshot_*.parquet")))
    assert len(files) >= 2
    for f in files:
        df = pd.read_parquet(f)
        assert {c: str(t) for c, t in df.dtypes.items()} == SNAPSHOT
        assert np.isfinite(df.select_dtypes("number").to_numpy(dtype=float)).all()
        assert df["time_s"].nunique() == 1
        assert (df["fragment_id"] == 0).any()
    assert pl.read_parquet(files[-1]).height == len(pd.read_parquet(files[-1]))


def test_entry_plots_exist(small_run):
    for name in ["rotation_vs_height", "porosity_vs_height", "bonds_vs_height", "temperature_vs_height",
                 "temperature_cut", "grain_density"]:
        png = small_run / f"{name}.png"
        assert png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


def test_plots_only_redraws_from_the_history(small_run, tmp_path):
    import json
    import shutil
    from conftest import ROOT, stage
    run = tmp_path / "run"
    shutil.copytree(small_run, run)
    (run / "rotation_vs_height.png").unlink()
    r = stage("dustball-entry", "--config", ROOT / "pipeline.toml", "--scene", "small", "--run-dir", run, "--plots-only")
    rows = json.loads(r.stdout)["plots_from_history_rows"]
    assert rows == len(pd.read_parquet(run / "entry_history.parquet"))
    assert (run / "rotation_vs_height.png").read_bytes()[:4] == b"\x89PNG"
