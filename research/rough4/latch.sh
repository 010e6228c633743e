#!/usr/bin/env bash
# The push-off latch prototype of docs/explanation/research/rough.md section 13: push_off_end = "toe-off-latched"
# (law (3) off for the rest of LOADING once the push-off foot has been push_off_latch_time s in the air), which
# research/rough4/latch.patch adds to biped/control (and its tests to tests/test_foot_clearance.py).  Not in the
# product (it did not raise the MFPT); this builds a patched copy of the checkout's HEAD in a temporary folder and
# walks the MFPT's walks there, appending JSON lines to research/rough4/sweep_latch.jsonl.
#   bash research/rough4/latch.sh [SEEDS [LATCH_TIME...]]      # e.g. bash research/rough4/latch.sh 20 0 0.005 0.01 0.02
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
seeds=${1:-20}; shift || true
times=("$@"); [ ${#times[@]} -gt 0 ] || times=(0.02)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
git -C "$repo" archive HEAD biped research/rough research/rough3 tests | tar -x -C "$work"
(cd "$work" && patch -p1 -s < "$repo/research/rough4/latch.patch")
R="clear+pos+push_off_step_gain=-90+push_off_step_ref=0.69"
variants=()
for t in "${times[@]}"; do variants+=("$R+push_off_end=toe-off-latched+push_off_latch_time=$t"); done
cd "$work" && PYTHONPATH="$work" "$repo/.venv/bin/python" research/rough3/sweep.py "${variants[@]}" --seeds "$seeds" \
    --out "$repo/research/rough4/sweep_latch.jsonl"
