#!/usr/bin/env python3
"""The DEM's wall time per long step, part by part, over windows of the
coupled stage's transient steps, from the `dem-trace` lines that
`DUSTBALL_DEM_TRACE=1 dustball-entry ...` writes to stderr (one per transient
step, cumulative since the mechanics were last made: the counts restart at
every boundary and are summed across).
The local stepping's columns: its wall time (selection and substeps), the
selection's alone, pair-substeps and the share of long steps whose
sub-stepped pairs changed (binaries from 2026-12-25's twenty-second session on).
Usage: python3 scripts/dem_trace_summary.py stderr.log [rows per window, default 100]
"""
import json
import sys

KEYS = ["drift_s", "rebuild_s", "pairs_s", "gather_s", "check_s", "friction_s", "long_step_s"]


def rows(path):
    prev, cum, out = None, None, []
    for line in open(path):
        if not line.startswith("dem-trace "):
            continue
        r = json.loads(line[len("dem-trace "):])
        cur = {k: r["timers"][k] for k in KEYS}
        cur.update(local_s=r["local"]["wall_s"], steps=r["steps"], rebuilds=r["neighbour_rebuilds"],
                   pair_substeps=r["local"]["pair_substeps"], grain_steps=r["local"]["grain_steps"],
                   selection_s=r["local"].get("selection_s", 0.0), selection_changes=r["local"].get("selection_changes", 0))
        if cum is None:
            cum = {k: 0.0 for k in cur}
        # a new DEM (a boundary): its counts start from zero
        base = prev if prev is not None and r["steps"] >= prev["steps"] else {k: 0.0 for k in cur}
        for k in cur:
            cum[k] += cur[k] - base[k]
        out.append((r["pairs"], dict(cum)))
        prev = cur
    return out


def main():
    out = rows(sys.argv[1])
    w = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    parts = KEYS + ["local_s"]
    print("| transient steps | DEM steps | rebuilds | pairs listed | " + " | ".join(k[:-2] for k in parts)
          + " | total (ms per DEM step) | of local: the selection | pair-substeps per DEM step | selection changes per DEM step |")
    print("|---|" + "---|" * (len(parts) + 7))
    for a in range(0, len(out) - w + 1, w):
        b = a + w - 1
        ca, cb = out[a][1], out[b][1]
        steps = cb["steps"] - ca["steps"]
        vals = [(cb[k] - ca[k]) / steps * 1e3 for k in parts]
        print(f"| {a}-{b} | {steps:.0f} | {cb['rebuilds'] - ca['rebuilds']:.0f} | {out[b][0]} | "
              + " | ".join(f"{v:.3f}" for v in vals)
              + f" | {sum(vals):.3f} | {(cb['selection_s'] - ca['selection_s']) / steps * 1e3:.3f}"
              + f" | {(cb['pair_substeps'] - ca['pair_substeps']) / steps:.0f}"
              + f" | {(cb['selection_changes'] - ca['selection_changes']) / steps:.2f} |")


if __name__ == "__main__":
    main()
