"""The committed scipy Radau reference is what its script produces."""
import json
import subprocess
import sys

from conftest import ROOT


def test_reference_script_reproduces_the_committed_reference(tmp_path):
    out = tmp_path / "ref.json"
    subprocess.run([sys.executable, str(ROOT / "tests/reference/reference_grain.py"), str(out)], check=True,
                   capture_output=True, cwd=ROOT)
    new = json.loads(out.read_text())
    old = json.loads((ROOT / "tests/reference/reference_grain.json").read_text())
    for a, b in zip(new["cases"], old["cases"]):
        for k in ["height_1pct_mass_loss_m", "height_peak_luminosity_m", "height_99pct_mass_loss_m"]:
            if b[k] is None:
                assert a[k] is None
            else:
                assert abs(a[k] - b[k]) < 0.01, (k, a[k], b[k])
