"""The committed scipy Radau reference is what its script produces."""
import json
import subprocess
import sys

from conftest import ROOT

HEIGHTS = ["height_1pct_mass_loss_m", "height_peak_luminosity_m", "height_99pct_mass_loss_m"]


def test_reference_script_reproduces_the_committed_reference(tmp_path):
    out = tmp_path / "ref.json"
    subprocess.run([sys.executable, str(ROOT / "tests/reference/reference_grain.py"), str(out)], check=True,
                   capture_output=True, cwd=ROOT)
    new = json.loads(out.read_text())
    old = json.loads((ROOT / "tests/reference/reference_grain.json").read_text())
    # the same cases, in the same order: an empty or shortened output fails
    assert len(old["cases"]) == 3
    assert [c["heat_of_ablation_J_kg"] for c in new["cases"]] == [c["heat_of_ablation_J_kg"] for c in old["cases"]]
    for a, b in zip(new["cases"], old["cases"], strict=True):
        for k in HEIGHTS:
            if b[k] is None:
                assert a[k] is None, k
            else:
                # the peak of a flat-topped light curve is ill-conditioned: its
                # height moves by centimetres between scipy versions (5.6 cm
                # with scipy 1.17 against the committed file); the event heights are exact to 1 cm
                tol = 1.0 if k == "height_peak_luminosity_m" else 0.01
                assert abs(a[k] - b[k]) < tol, (k, a[k], b[k])
        # the mass left when the integration ends (1 % at full ablation, or
        # what drag leaves): relative 1e-6, and the peak luminosity likewise
        for k in ["final_mass_fraction", "peak_luminosity_W"]:
            assert abs(a[k] / b[k] - 1.0) < 1e-6, (k, a[k], b[k])
