"""Stage 2-3 artifacts load in pandas and polars with the right dtypes and
provenance; the ablation stage accepts a user's separated.parquet and names
what is wrong with a bad one."""
import hashlib
import json
import shutil

import numpy as np
import pandas as pd
import polars as pl
import pyarrow.parquet as pq
import pytest

from conftest import ROOT, stage

F64 = "float64"
TABLES = {
    "separated.parquet": {"grain_id": "uint32", "release_time_s": F64, "x_m": F64, "y_m": F64, "z_m": F64,
                          "vx_m_s": F64, "vy_m_s": F64, "vz_m_s": F64, "mass_kg": F64, "radius_m": F64,
                          "temperature_K": F64},
    "tracks.parquet": {"grain_id": "uint32", "time_s": F64, "height_m": F64, "distance_m": F64, "speed_m_s": F64,
                       "mass_kg": F64, "temperature_K": F64, "luminosity_W": F64},
    "lightcurve.parquet": {"time_s": F64, "height_m": F64, "luminosity_W": F64, "abs_mag": F64, "luminous": "bool",
                           "grains_alive": "uint32"},
    "deceleration.parquet": {"time_s": F64, "height_m": F64, "lag_m": F64, "height_lag_m": F64},
    "thi_scan.parquet": {"time_s": F64, "height_m": F64, "intensity_W": F64},
    "trail.parquet": {"reference_height_m": F64, "time_s": F64, "leader_height_m": F64, "distance_behind_m": F64,
                      "intensity_W": F64, "relative_intensity": F64},
    "wake.parquet": {"time_s": F64, "height_m": F64, "wake_length_m": F64, "luminous_grains": "uint32"},
}


@pytest.mark.parametrize("name", sorted(TABLES))
def test_tables_load_with_dtypes(small_run, name):
    df = pd.read_parquet(small_run / name)
    assert {c: str(t) for c, t in df.dtypes.items()} == TABLES[name]
    assert len(df) > 0
    num = df.select_dtypes("number").to_numpy(dtype=float)
    assert np.isfinite(num).all()
    pdf = pl.read_parquet(small_run / name)
    assert pdf.height == len(df)


def test_provenance_chain(small_run):
    def md(name):
        return {k.decode(): v.decode() for k, v in pq.read_metadata(small_run / name).metadata.items()}
    sep_hash = hashlib.sha256((small_run / "separated.parquet").read_bytes()).hexdigest()
    agg_hash = hashlib.sha256((small_run / "aggregate.parquet").read_bytes()).hexdigest()
    assert json.loads(md("separated.parquet")["dustball.inputs"]) == {"aggregate.parquet": agg_hash}
    assert json.loads(md("tracks.parquet")["dustball.inputs"]) == {"separated.parquet": sep_hash}
    assert md("lightcurve.parquet")["dustball.stage"] == "dustball-ablate"
    assert "ablation" in md("lightcurve.parquet")["dustball.config_sections"].split(",")


def test_tracks_physics(small_run):
    t = pl.read_parquet(small_run / "tracks.parquet")
    # mass never increases along a track; time increases
    g = t.sort(["grain_id", "time_s"]).group_by("grain_id", maintain_order=True).agg(
        (pl.col("mass_kg").diff() > 0).sum().alias("ups"), (pl.col("time_s").diff() <= 0).sum().alias("back"))
    assert g["ups"].sum() == 0 and g["back"].sum() == 0
    # the light curve is the sum of the grains' luminosity at each time
    lc = pl.read_parquet(small_run / "lightcurve.parquet")
    s = t.group_by("time_s").agg(pl.col("luminosity_W").sum()).sort("time_s")
    j = lc.join(s, on="time_s", suffix="_tracks")
    assert np.allclose(j["luminosity_W"], j["luminosity_W_tracks"], rtol=1e-9, atol=0)
    # magnitudes follow from the luminosity with P0 = 1500 W
    lit = lc.filter(pl.col("luminous"))
    assert np.allclose(lit["abs_mag"], -2.5 * np.log10(lit["luminosity_W"] / 1500.0), atol=1e-9)


def test_user_written_separated_file_is_accepted(small_run, tmp_path):
    df = pd.read_parquet(small_run / "separated.parquet").head(50)
    df["grain_id"] = df["grain_id"].astype("int64")
    df["temperature_K"] = df["temperature_K"].astype("float32")
    df.to_parquet(tmp_path / "separated.parquet")  # no dustball metadata
    r = stage("dustball-ablate", "--config", ROOT / "pipeline.toml", "--scene", "small", "--run-dir", tmp_path)
    assert json.loads(r.stdout)["grains"] == 50
    assert len(pd.read_parquet(tmp_path / "tracks.parquet")) > 0


def test_bad_separated_file_is_named_and_nothing_written(small_run, tmp_path):
    df = pd.read_parquet(small_run / "separated.parquet").head(10).drop(columns=["vz_m_s"])
    df.to_parquet(tmp_path / "separated.parquet")
    r = stage("dustball-ablate", "--run-dir", tmp_path, check=False)
    assert r.returncode == 2
    assert "separated.parquet" in r.stderr and "`vz_m_s` is missing" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["separated.parquet"]
    df = pd.read_parquet(small_run / "separated.parquet").head(10)
    df.loc[3, "mass_kg"] = -1.0
    df.to_parquet(tmp_path / "separated.parquet")
    r = stage("dustball-ablate", "--run-dir", tmp_path, check=False)
    assert r.returncode == 2 and "row 3" in r.stderr and "mass_kg" in r.stderr
    (tmp_path / "separated.parquet").write_bytes(b"not parquet at all")
    r = stage("dustball-ablate", "--run-dir", tmp_path, check=False)
    assert r.returncode == 2 and "not a readable Parquet file" in r.stderr


def test_missing_input_artifact_is_named(tmp_path):
    r = stage("dustball-entry", "--run-dir", tmp_path, check=False)
    assert r.returncode == 2 and "aggregate.parquet" in r.stderr and "cannot open" in r.stderr
    assert list(tmp_path.iterdir()) == []
