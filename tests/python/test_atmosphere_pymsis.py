"""dustball's NRLMSISE-00 table against pymsis (NRLMSISE-00, version 0) for the
configured date and site: within 1 % from 60 to 400 km."""
import json

import numpy as np
import pymsis

from conftest import ROOT, stage


def test_table_matches_pymsis():
    out = json.loads(stage("dustball-validate", "--config", ROOT / "pipeline.toml", "atmosphere").stdout)
    h = np.array([r["height_m"] for r in out["rows"]])
    rho = np.array([r["density_kg_m3"] for r in out["rows"]])
    n2 = np.array([r["n2_number_density_m3"] for r in out["rows"]])
    temp = np.array([r["temperature_K"] for r in out["rows"]])
    ref = pymsis.calculate(np.datetime64("2005-10-08T16:05"), 14.78, 49.91, h / 1e3, 78.8, 94.2, [[26.0] * 7],
                           version=0)
    ref = np.asarray(ref, dtype=float).reshape(len(h), -1)
    assert np.max(np.abs(rho / ref[:, 0] - 1)) < 0.01
    assert np.max(np.abs(n2 / ref[:, 1] - 1)) < 0.01
    assert np.max(np.abs(temp / ref[:, -1] - 1)) < 0.01
