#!/bin/sh
# Quick screen of a gain file for issue 17's targets 4 and 5 (helper bisect; research/uprighth/screen.sh without
# its walk): the referee's start speeds and floor steps alone (biped robustness, every other axis 'none'), as JSON.
#   sh research/bisect/screen.sh GAINS.json OUT.json
set -e
py=.venv/bin/python
$py -m biped robustness --gains "$1" --json --slopes none --mass-changes none --torso-mass-changes none \
  --frictions none --motor-strength-changes none --push-impulses none --rough-heights none \
  --start-speeds 0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1.0,1.1,1.2 --floor-steps=-0.03,0.015 > "$2"
$py - "$2" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
starts = [c["value"] for c in d["cases"] if c["kind"] == "start_speed" and c["survived"]]
floor = {}
for c in d["cases"]:
    if c["kind"] == "floor_step":
        f = floor.setdefault(f'{c["value"]:+g}', [0, 0])
        f[0] += bool(c["survived"]); f[1] += 1
print(json.dumps({"starts_survived": starts, "floor_steps": {k: f"{s}/{n}" for k, (s, n) in floor.items()}}))
PY
