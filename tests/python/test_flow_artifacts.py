"""dustball-flow's tables load in pandas and polars with the documented dtypes,
and their numbers hang together (independent recomputation in numpy)."""
import json

import numpy as np
import pandas as pd
import polars as pl
import pyarrow.parquet as pq
import pytest

from conftest import ROOT, stage


@pytest.fixture(scope="module")
def flow_run(small_run):
    out = stage(
        "dustball-flow", "--config", ROOT / "pipeline.toml", "--scene", "small", "--run-dir", small_run,
        "--height-m", "110000", "--molecules", "200000", "--view-factors", "--rays-per-grain", "2000",
    )
    return small_run, json.loads(out.stdout)


def test_grain_loads_schema_and_totals(flow_run):
    run, summary = flow_run
    df = pd.read_parquet(run / "grain_loads.parquet")
    agg = pd.read_parquet(run / "aggregate.parquet")
    assert len(df) == len(agg)
    assert (df["grain_id"].to_numpy() == agg["grain_id"].to_numpy()).all()
    assert str(df["grain_id"].dtype) == "uint32" and str(df["hits"].dtype) == "int64"
    for c in ["fx_N", "fy_N", "fz_N", "heat_W", "fx_err_N", "fy_err_N", "fz_err_N", "heat_err_W", "wall_temperature_K"]:
        assert str(df[c].dtype) == "float64" and np.isfinite(df[c]).all(), c
    # the JSON totals are the sums of the per-grain loads
    assert np.isclose(df["fx_N"].sum(), summary["force_N"][0], rtol=1e-9)
    assert np.isclose(df["heat_W"].sum(), summary["heat_W"], rtol=1e-9)
    assert df["hits"].sum() == summary["interactions"]
    # drag pushes downstream; the drag coefficient is near 2 in hypersonic free-molecular flow
    assert summary["free_stream"]["speed_ratio"] > 20
    assert 1.9 < summary["drag_coefficient"] < 2.3
    assert (df["fx_err_N"] >= 0).all()
    # polars reads it too, units in the column names
    p = pl.read_parquet(run / "grain_loads.parquet")
    assert p.schema["fx_N"] == pl.Float64 and p.height == len(df)
    meta = pq.read_metadata(run / "grain_loads.parquet").metadata
    assert meta[b"dustball.stage"] == b"dustball-flow"


def test_view_factor_tables(flow_run):
    run, summary = flow_run
    vf = pl.read_parquet(run / "view_factors.parquet")
    g = pl.read_parquet(run / "view_factor_grains.parquet")
    assert vf.schema["from_grain_id"] == pl.UInt32 and vf.schema["view_factor"] == pl.Float64
    assert vf.height == summary["view_factors"]["nonzeros"]
    rows = vf.group_by("from_grain_id").agg(pl.col("view_factor").sum().alias("s"))
    j = g.join(rows, left_on="grain_id", right_on="from_grain_id", how="left").fill_null(0.0)
    # closure: each grain's emission is received, escapes or is buried
    total = j["s"] + j["escape_fraction"] + j["buried_fraction"]
    assert np.allclose(total.to_numpy(), 1.0, atol=1e-9)
    # reciprocity A_i F_ij = A_j F_ji on every pair, including a pair seen in
    # one direction only: its missing entry's error is the binomial error of
    # the count reciprocity implies (rays per grain from the summary)
    rays = summary["view_factors"]["rays_per_grain"]
    a = dict(zip(g["grain_id"].to_list(), g["area_m2"].to_list()))
    d = {(i, k): (f, e) for i, k, f, e in vf.select(["from_grain_id", "to_grain_id", "view_factor", "view_factor_err"]).iter_rows()}
    checked, one_way, beyond3 = 0, 0, 0
    for (i, k), (f, e) in d.items():
        if (k, i) in d:
            if k < i:
                continue
            f2, e2 = d[(k, i)]
        else:
            f2 = 0.0
            p = min(a[i] * f / a[k], 1.0)
            e2 = np.sqrt(p * (1.0 - p) / rays)
            one_way += 1
        sd = np.hypot(a[i] * e, a[k] * e2)
        z = abs(a[i] * f - a[k] * f2) / sd
        assert z < 5.0, ((i, k), f, f2, z)
        beyond3 += z > 3.0
        checked += 1
    assert checked > 100 and one_way > 0
    assert beyond3 < 0.01 * checked + 3, (beyond3, checked)
