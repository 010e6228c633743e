#!/bin/sh
# The sampled referee (seeds 0 and 1, 200 scenarios of 20 s, one worker) of robust-hold, robust-hold with the
# swing timing of research/push3/swing-3.toml as a config, and rough-all's learned best, then rough-all's
# referee row; one job after the other (docs/explanation/research/heldout.md sections 2-3).
# research/heldout/rough-all_best.json is runs/heldout-rough-all/best.json of rough-all.toml's run, copied.
#   nice -n 10 sh research/heldout/measure.sh
set -e
B=.venv/bin/biped
D=research/heldout
S="--sample 200 --duration 20 --json --workers 1"
uptime
$B robustness --gains robust-hold $S --sample-seed 1 > $D/sampled_robust-hold_seed1.json; uptime
$B robustness --gains robust-hold --config research/push3/swing-3.toml $S --sample-seed 0 > $D/sampled_swing-3_seed0.json; uptime
$B robustness --gains robust-hold --config research/push3/swing-3.toml $S --sample-seed 1 > $D/sampled_swing-3_seed1.json; uptime
$B robustness --gains $D/rough-all_best.json $S --sample-seed 0 > $D/sampled_rough-all_seed0.json; uptime
$B robustness --gains $D/rough-all_best.json $S --sample-seed 1 > $D/sampled_rough-all_seed1.json; uptime
.venv/bin/python research/referee_row.py $D/rough-all_best.json --mfpt 0.01 --out $D/referee_rough-all.json; uptime
