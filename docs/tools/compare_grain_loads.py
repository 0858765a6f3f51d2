"""Per-grain comparison of two `dustball-flow` runs (e.g. DSMC against the
collisionless solver): totals from their JSON, per-grain heat and drag from
grain_loads.parquet.

    python3 docs/tools/compare_grain_loads.py RUN_A RUN_B

RUN_* are run directories holding out.json (the stage's stdout) and
grain_loads.parquet. Prints a Markdown summary: the difference of total drag
and heat with its error, and, over the 10 % most heated grains of RUN_B, the
median relative difference of heat and drag, the median statistical error
of each run, and the rms of the z-scores (A − B)/√(σA² + σB²) — about 1 when
the two differ only by noise.
"""
import json
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq


def load(run):
    run = Path(run)
    meta = json.loads((run / "out.json").read_text())
    t = pq.read_table(run / "grain_loads.parquet").to_pandas().set_index("grain_id").sort_index()
    return meta, t


def main(a_dir, b_dir):
    ma, a = load(a_dir)
    mb, b = load(b_dir)
    assert (a.index == b.index).all(), "the two runs are not of the same aggregate"
    print(f"| | A: {ma['solver']} | B: {mb['solver']} | A / B − 1 |")
    print("|---|---|---|---|")
    for key, name in [("drag_coefficient", "C_D"), ("heat_transfer_coefficient", "C_H")]:
        va, ea, vb, eb = ma[key], ma[key + "_err"], mb[key], mb[key + "_err"]
        d = va / vb - 1.0
        e = np.hypot(ea / vb, va * eb / vb**2)
        print(f"| {name} | {va:.4f} ± {ea:.4f} | {vb:.4f} ± {eb:.4f} | {100 * d:+.2f} ± {100 * e:.2f} % |")
    print(f"| wall time (s) | {ma['wall_time_s']:.1f} | {mb['wall_time_s']:.1f} | × {ma['wall_time_s'] / mb['wall_time_s']:.0f} |")
    top = b["heat_W"] >= np.quantile(b["heat_W"], 0.9)
    print()
    print("| 10 % most heated grains | heat | drag (fx) |")
    print("|---|---|---|")
    rows = {}
    for col, err in [("heat_W", "heat_err_W"), ("fx_N", "fx_err_N")]:
        x, y = a.loc[top, col], b.loc[top, col]
        sx, sy = a.loc[top, err], b.loc[top, err]
        z = (x - y) / np.sqrt(sx**2 + sy**2)
        rows[col] = (np.median(x / y - 1.0), np.median(sx / np.abs(x)), np.median(sy / np.abs(y)), np.sqrt(np.mean(z**2)))
    h, f = rows["heat_W"], rows["fx_N"]
    print(f"| median (A − B)/B | {100 * h[0]:+.1f} % | {100 * f[0]:+.1f} % |")
    print(f"| median error of A | {100 * h[1]:.1f} % | {100 * f[1]:.1f} % |")
    print(f"| median error of B | {100 * h[2]:.1f} % | {100 * f[2]:.1f} % |")
    print(f"| rms z-score | {h[3]:.2f} | {f[3]:.2f} |")
    print(f"| grains | {int(top.sum())} | |")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
