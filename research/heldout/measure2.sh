#!/bin/sh
# The sampled referee (seeds 0 and 1, 200 scenarios of 20 s, one worker) of robust-hold with helper rough3's
# clearance and push-off step law as a config (research/rough3/push_off_step_refit.toml; rough.md section 12):
# the second killer, rough ground, answered by a law instead of a re-learn (heldout.md section 3).
#   nice -n 10 sh research/heldout/measure2.sh
set -e
B=.venv/bin/biped
D=research/heldout
S="--sample 200 --duration 20 --json --workers 1"
uptime
$B robustness --gains robust-hold --config research/rough3/push_off_step_refit.toml $S --sample-seed 0 > $D/sampled_pos-refit_seed0.json; uptime
$B robustness --gains robust-hold --config research/rough3/push_off_step_refit.toml $S --sample-seed 1 > $D/sampled_pos-refit_seed1.json; uptime
