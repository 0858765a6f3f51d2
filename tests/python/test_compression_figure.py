"""`dustball-tools compression-figure` (issue 18, the paper's Fig. 3a/3b)
against an independent computation: a known rigid motion plus a known
displacement of a few grains, written with pandas as a user's
separated.parquet. The tool must remove the rigid motion (Kabsch) and report
exactly the displacement that is left, and the porosities of both states."""
import json

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from conftest import ROOT, stage


def test_the_figure_tool_removes_the_rigid_motion_and_reports_the_deformation(tmp_path):
    stage("dustball-aggregate", "--config", ROOT / "pipeline.toml", "--scene", "small", "--run-dir", tmp_path)
    agg = pd.read_parquet(tmp_path / "aggregate.parquet")
    xyz = agg[["x_m", "y_m", "z_m"]].to_numpy()
    m = agg["mass_kg"].to_numpy()
    moved = xyz.copy()
    moved[:10, 0] += 20e-6  # ten grains moved by 20 µm along x
    rot = Rotation.from_euler("xyz", [0.4, -0.9, 2.2])
    b = rot.apply(moved) + np.array([1.0e5, -3.0, 1.6e5])  # far away, as in the Earth frame
    sep = pd.DataFrame({
        "grain_id": agg["grain_id"].astype("uint32"), "release_time_s": 0.1,
        "x_m": b[:, 0], "y_m": b[:, 1], "z_m": b[:, 2],
        "vx_m_s": 0.0, "vy_m_s": 0.0, "vz_m_s": 0.0,
        "mass_kg": m, "radius_m": agg["radius_m"], "temperature_K": 200.0,
    })
    sep.to_parquet(tmp_path / "separated.parquet", index=False)
    out = stage("dustball-tools", "--config", ROOT / "pipeline.toml", "compression-figure",
                "--before", tmp_path / "aggregate.parquet", "--after", tmp_path / "separated.parquet",
                "--out", tmp_path / "fig.png")
    r = json.loads(out.stdout)
    assert r["grains_shared"] == len(agg)
    # the best rigid fit of `moved` onto `xyz`, independently (mass weights)
    w = m / m.sum()
    ca, cb = w @ xyz, w @ moved
    u, _, vt = np.linalg.svd(((xyz - ca) * w[:, None]).T @ (moved - cb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    best = vt.T @ np.diag([1, 1, d]) @ u.T
    res = (moved - cb) - (xyz - ca) @ best.T
    expect = np.sqrt((w * (res ** 2).sum(1)).sum())
    assert 1e-6 < expect < 20e-6
    assert abs(r["rms_non_rigid_displacement_m"] / expect - 1) < 1e-6, (r, expect)
    # a rigid motion does not change the porosity; ten grains moved by a third of a radius change it little
    assert abs(r["porosity_before"] - r["porosity_after"]) < 2e-3
    assert 0.85 < r["porosity_before"] < 0.95
    png = (tmp_path / "fig.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")
    assert (width, height) == (2 * 700 + 130, 700)
