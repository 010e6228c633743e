#!/bin/sh
# First pass of research/step4/variants.py: every variant's MFPT on +-1 cm (the referee's 20 walks), no grid.
#   nice -n 10 sh research/step4/variants.sh
set -e
V="nice -n 10 .venv/bin/python research/step4/variants.py --no-grid"
R=cfg=research/rough3/push_off_step_refit.toml
$V r=1 r=0.1 deadbeat $R $R+r=1 p=theta_sp2,kpo,theta_sp3,balance_cd,balance_cv p=theta_sp2 p=kpo \
   lim=2 r=1+lim=8 dur=60 deadbeat+x=0.5 p=theta_sp2,kpo,theta_sp3,omega_sp2
