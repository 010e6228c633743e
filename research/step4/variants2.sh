#!/bin/sh
# Second pass of research/step4/variants.py: 60-walk MFPTs for the claims, then the grid (pushes at every phase,
# -3 / +1.5 cm floor steps, starts) of the variants the first pass (variants.sh) left in question.
#   nice -n 10 sh research/step4/variants2.sh
set -e
V="nice -n 10 .venv/bin/python research/step4/variants.py"
C=cfg=research/rough3/clearance.toml
$V --no-grid --seeds 60 off+$C $C+tol=2 off base
$V $C+tol=2 off+$C r=0.1 p=kpo p=theta_sp2,kpo,theta_sp3,balance_cd,balance_cv
.venv/bin/biped robustness --gains robust --config research/step4/balance_off.toml --sample 200 --duration 20 --json --workers 1 --sample-seed 0 > research/step4/sampled_both_off_seed0.json
# the same grid for robust itself and the product's design, and two more LQR variants
$V off base r=1 dur=60
# the push-off step law (target 6's best) with the step feedback, on 60 walks (rough3's 60 walks without it: 196, 142-279)
nice -n 10 .venv/bin/python research/step4/variants.py --no-grid --seeds 60 cfg=research/rough3/push_off_step_refit.toml+tol=2
# more of the clearance with the step feedback, and 60 walks of the two 20-walk variants above robust's 28.85
C2=$C+tol=2
$V $C2+r=1 $C2+p=kpo
$V --no-grid --seeds 60 dur=60 p=kpo
$V --no-grid --seeds 60 $C2+p=kpo
