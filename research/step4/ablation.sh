#!/bin/sh
# Issue 17, step feedback on the re-shipped robust (helper step4): the referee rows of the ablation
# (docs/explanation/step_feedback.md, "On the re-shipped robust").  One job after the other, one worker.
#   research/step4/robust_sf.json is written by
#     biped analyze --gains robust --design-step-feedback research/step4/robust_sf.json
#   (robust's gains and settings with the designed controller.step_feedback table).
#   research/step4/balance_off.toml is [controller] balance_feedback = "off".
# robust's own row (step feedback off, balance on) is research/robust_hold/referee_robust-hold.json and
# sampled_robust-hold.json: robust IS robust-hold's gains and settings (tests/test_named_gaits.py).
#   nice -n 10 sh research/step4/ablation.sh
set -e
B=.venv/bin/biped
P=.venv/bin/python
D=research/step4
S="--sample 200 --duration 20 --json --workers 1 --sample-seed 0"
uptime
$P research/referee_row.py $D/robust_sf.json --mfpt 0.01 --out $D/referee_sf.json > /dev/null; uptime
$B robustness --gains $D/robust_sf.json $S > $D/sampled_sf_seed0.json; uptime
# balance feedback off: robust without step feedback (both off), and with it (the design on the balance-on cycle:
# robust with balance_feedback = "off" falls at 1.9 s, so it has no cycle of its own to design on)
$P research/referee_row.py robust --config $D/balance_off.toml --mfpt 0.01 --out $D/referee_both_off.json > /dev/null; uptime
$P research/referee_row.py $D/robust_sf.json --config $D/balance_off.toml --mfpt 0.01 --out $D/referee_sf_balance_off.json > /dev/null; uptime
# the one variant near a gain on rough ground: robust with the swing-foot clearance and the step feedback designed
# for it (biped analyze --gains robust --config research/rough3/clearance.toml --design-step-feedback F.json --tolerance 2;
# research/step4/variants.py's cfg=research/rough3/clearance.toml+tol=2 wrote the same table)
G=$D/variants/cfg-research_rough3_clearance.toml+tol-2.json
$P research/referee_row.py $G --config research/rough3/clearance.toml --mfpt 0.01 --out $D/referee_clearance_sf.json > /dev/null; uptime
$B robustness --gains $G --config research/rough3/clearance.toml $S > $D/sampled_clearance_sf_seed0.json; uptime
