"""aggregate.parquet loads in pandas (pyarrow) and polars with the right dtypes,
carries its provenance, and meets the porosity and mass-law targets when checked
with independent tools (scipy's Qhull and KS test)."""
import hashlib
import json
import tomllib

import numpy as np
import pandas as pd
import polars as pl
import pyarrow.parquet as pq
import pytest
from scipy import spatial, stats

COLUMNS = {"grain_id": "uint32", "x_m": "float64", "y_m": "float64", "z_m": "float64",
           "radius_m": "float64", "mass_kg": "float64", "bonds": "uint32"}


def test_loads_in_pandas_with_dtypes(small_run):
    df = pd.read_parquet(small_run / "aggregate.parquet")
    assert {c: str(t) for c, t in df.dtypes.items()} == COLUMNS
    assert (df.grain_id.to_numpy() == np.arange(len(df))).all()
    assert np.isfinite(df.drop(columns=["grain_id", "bonds"]).to_numpy()).all()


def test_loads_in_polars_with_dtypes(small_run):
    df = pl.read_parquet(small_run / "aggregate.parquet")
    assert df.schema["grain_id"] == pl.UInt32
    assert df.schema["bonds"] == pl.UInt32
    for c in ["x_m", "y_m", "z_m", "radius_m", "mass_kg"]:
        assert df.schema[c] == pl.Float64
    assert df.height > 300  # the default scene: ~400 grains


def test_provenance_metadata(small_run):
    md = {k.decode(): v.decode() for k, v in pq.read_metadata(small_run / "aggregate.parquet").metadata.items()}
    assert md["dustball.stage"] == "dustball-aggregate"
    assert md["dustball.config_sections"] == "material,aggregate"
    assert md["dustball.seed"] == "1"
    assert json.loads(md["dustball.inputs"]) == {}
    cfg = tomllib.loads(md["dustball.config_toml"])
    assert cfg["aggregate"]["mass_kg"] == 1.5e-7  # the scene's override
    assert cfg["material"]["grain_density_kg_m3"] == 3000.0
    assert hashlib.sha256(md["dustball.config_toml"].encode()).hexdigest() == md["dustball.config_hash"]
    field = pq.read_schema(small_run / "aggregate.parquet").field("radius_m")
    assert field.metadata[b"unit"] == b"m"


def fibonacci(n):
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    phi = np.pi * (3 - np.sqrt(5)) * np.arange(n)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def test_porosity_by_an_independent_hull(small_run):
    """scipy's Qhull on 2000 points per grain (every grain, no shortcut: the
    converged hull) against the porosity and hull volume the stage reports,
    and against the target."""
    df = pd.read_parquet(small_run / "aggregate.parquet")
    md = pq.read_metadata(small_run / "aggregate.parquet").metadata
    c = df[["x_m", "y_m", "z_m"]].to_numpy()
    r = df.radius_m.to_numpy()
    pts = (c[:, None, :] + r[:, None, None] * fibonacci(2000)[None, :, :]).reshape(-1, 3)
    hull = spatial.ConvexHull(pts)
    solid = (4 / 3 * np.pi * r ** 3).sum()
    porosity = 1 - solid / hull.volume
    # the stage's hull is inscribed (100 points per grain): smaller than the
    # converged one by about 3 (r/R)(1 - cos 12°) = 3.3e-3 for this scene
    # (docs/model.md; measured 2.1e-3), so its porosity is low by ~2e-4
    deficit = 1 - float(md[b"dustball.hull_volume_m3"]) / hull.volume
    assert 0 < deficit < 3.3e-3, deficit
    assert 0 < porosity - float(md[b"dustball.porosity"]) < 3.3e-4, (porosity, md[b"dustball.porosity"])
    # the scene's target 0.90 within its aggregate.porosity_tolerance = 0.01
    assert abs(porosity - 0.90) <= 0.01, porosity
    # and the mass: within one grain mass of the scene's target
    assert abs(df.mass_kg.sum() - 1.5e-7) <= 5.5e-10


def test_grain_masses_follow_eq7(small_run):
    m = pd.read_parquet(small_run / "aggregate.parquet").mass_kg.to_numpy()
    ml, mu, s = 2.8e-10, 5.5e-10, 2.5
    cdf = lambda x: (np.clip(x, ml, mu) ** (1 - s) - ml ** (1 - s)) / (mu ** (1 - s) - ml ** (1 - s))
    assert stats.kstest(m, cdf).pvalue > 0.01
    # the same test rejects a uniform law on the same interval
    assert stats.kstest(m, stats.uniform(loc=ml, scale=mu - ml).cdf).pvalue < 0.01
