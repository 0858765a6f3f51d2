#!/usr/bin/env python3
"""A run's final state as a new aggregate: reads RUN/aggregate.parquet and
RUN/separated.parquet (all grains handed over at once, e.g. at the end of a
DEM budget), maps the separated grains back into the aggregate's frame by
the best rigid motion (Kabsch, mass weights; flow along +x again), centres
them on their centre of mass and writes OUT (aggregate.parquet columns), so
that a new run can start from the deformed aggregate.

Usage: python3 scripts/state_as_aggregate.py RUN OUT
Wrote tests/reference/compressed_200km_30ms_aggregate.parquet from the
30 ms compression run at 200 km (consistent reading; docs/validation.md).
"""
import sys

import numpy as np
import pandas as pd

from rigid_fit import rigid_fit


def main():
    run, out = sys.argv[1], sys.argv[2]
    agg = pd.read_parquet(f"{run}/aggregate.parquet").sort_values("grain_id")
    sep = pd.read_parquet(f"{run}/separated.parquet").sort_values("grain_id")
    if len(agg) != len(sep) or (agg.grain_id.values != sep.grain_id.values).any():
        sys.exit(f"{run}: separated.parquet must hold every grain of aggregate.parquet")
    xyz = ["x_m", "y_m", "z_m"]
    a, b, m = agg[xyz].to_numpy(), sep[xyz].to_numpy(), agg["mass_kg"].to_numpy()
    w = m / m.sum()
    r, ca, cb = rigid_fit(a, b, m)
    back = (b - cb) @ r + ca  # Rᵀ (b − c_b) + c_a, row by row
    back -= w @ back
    pd.DataFrame({"grain_id": agg.grain_id.astype("uint32").values, "x_m": back[:, 0], "y_m": back[:, 1], "z_m": back[:, 2],
                  "radius_m": sep.radius_m.values, "mass_kg": sep.mass_kg.values}).to_parquet(out, index=False)
    print(f"rms non-rigid displacement {np.sqrt((w * ((back + ca - a) ** 2).sum(1)).sum()):.3e} m")


if __name__ == "__main__":
    main()
