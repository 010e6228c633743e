# The step-to-step feedback designs research/rough/timing/sweep.py's "+sf" variants use (rough.md section 7).
# Each writes the gain set (the base's gains and settings, with controller.step_feedback) and its report (.txt).
set -e
B="nice -n 10 .venv/bin/biped analyze"
$B --gains robust-floor-start --design-step-feedback research/rough/timing/sf_rfs.json > research/rough/timing/sf_rfs.txt
$B --gains robust-floor-start --config research/rough/clearance.toml --design-step-feedback research/rough/timing/sf_rfs_clearance.json > research/rough/timing/sf_rfs_clearance.txt
$B --gains research/rough/rough-a_best.json --design-step-feedback research/rough/timing/sf_rough-a.json > research/rough/timing/sf_rough-a.txt
# rough-a without its clearance: "no limit cycle to design step feedback on" over 30 s (the tail jitters 0.63, one tick moves 0.91)
$B --gains research/rough/rough-a_best.json --config research/rough/timing/noclearance.toml --design-step-feedback research/rough/timing/sf_rough-a_noclearance.json > research/rough/timing/sf_rough-a_noclearance.txt || true
