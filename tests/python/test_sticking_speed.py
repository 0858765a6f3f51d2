"""The DEM's sticking speed of two 50 µm grains against an independent
reference: the two-grain ODE of Eq. 25 with its clamp, integrated by scipy
(tests/reference/sticking_speed.py), not by the code under test. The Rust
side (tests/dem_collide.rs) reads the committed tests/reference/sticking_speed.json."""
import json
import sys

import pytest

from conftest import ROOT, stage

sys.path.insert(0, str(ROOT / "tests" / "reference"))
import sticking_speed as ref  # noqa: E402

COMMITTED = {(c["diameter_m"], c["dissipation_s"]): c["sticking_speed_m_s"]
             for c in json.loads((ROOT / "tests/reference/sticking_speed.json").read_text())["cases"]}


def dem(a_s, dt_s):
    out = stage("dustball-collide", "--config", ROOT / "pipeline.toml", "--diameter-m", "50e-6", "--find-sticking-speed",
                "--set", f"dem.dissipation_s={a_s}", "--set", f"dem.time_step_s={dt_s}")
    return json.loads(out.stdout)["sticking_speed_m_s"]


def test_the_committed_reference_is_what_the_script_gives():
    assert [(d, a) for d, a in ref.CASES] == list(COMMITTED)
    for (d, a), v in COMMITTED.items():
        assert abs(ref.sticking_speed(d, a, rel_tol=1e-6) / v - 1) < 2e-6


@pytest.mark.parametrize("a_s", [3.26e-7, 3e-7])
def test_the_stage_converges_to_the_ode(a_s):
    exact = COMMITTED[(50e-6, a_s)]
    # dt → 0: the stage's bisection stops at a relative width of 1e-4
    fine = dem(a_s, 1e-10)
    assert abs(fine / exact - 1) < 3e-4, (fine, exact)
    # the default step (1e-8 s): within the 1 % that docs/validation.md states
    default = dem(a_s, 1e-8)
    assert abs(default / exact - 1) < 0.01, (default, exact)
    if a_s == 3.26e-7:
        # the default A gives 0.1687 m/s: the paper's 0.17 m/s within 1 %
        assert abs(exact / 0.17 - 1) < 0.01, exact
    else:
        # the paper's A = 3e-7 s falls 22 % short of 0.17 m/s with Eq. 25 as written
        assert 0.125 < exact < 0.14, exact
