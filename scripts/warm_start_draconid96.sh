#!/bin/bash
# The warm-started damper sweep (dem.damper_warm_start with dem.quiet_step_factor
# = 2.5, docs/model.md "The warm-started damper sweep") on draconid96 against the
# cold sweep at the quiet step 1.25e-8 s (the default before 2026-12-25): the
# window of scripts/ab_draconid96.sh, cold first.
# Usage: H=123e3 T=6e-4 FROM=3.5e-4 ROUNDS=1 bash scripts/warm_start_draconid96.sh   (after cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
R=runs/warm_start_d96 A_NAME=cold A_SETS="dem.damper_warm_start=false dem.quiet_step_factor=1.25" \
  B_NAME=warm B_SETS="dem.damper_warm_start=true dem.quiet_step_factor=2.5" exec bash scripts/ab_draconid96.sh
