#!/bin/sh
# Quick screen of a gain file for issue 17's targets 1, 2, 4 and 5 (helper uprighth): the 60 s walk, then the
# referee's start speeds and floor steps alone (biped robustness, every other axis 'none'), as JSON lines.
#   sh research/uprighth/screen.sh GAINS.json [CONFIG.toml]
set -e
G=$1; C=${2:+--config $2}
py=.venv/bin/python
$py -m biped walk --gains "$G" $C --duration 60 --json | $py -c "import json,sys; d=json.load(sys.stdin); print(json.dumps({k: d[k] for k in d if k in ('mean_abs_torso_pitch_rad','mean_speed_mps','cost_of_transport','joints_out_of_range','balance_time_s','fell')}))"
$py -m biped robustness --gains "$G" $C --json --slopes none --mass-changes none --torso-mass-changes none \
  --frictions none --motor-strength-changes none --push-impulses none --rough-heights none \
  --start-speeds 0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1.0,1.1,1.2 --floor-steps=-0.03,0.015 > /tmp/uprighth_screen.json
$py - <<'PY'
import json
d = json.load(open("/tmp/uprighth_screen.json"))
starts = [c["value"] for c in d["cases"] if c["kind"] == "start_speed" and c["survived"]]
floor = {}
for c in d["cases"]:
    if c["kind"] == "floor_step":
        f = floor.setdefault(f'{c["value"]:+g}', [0, 0, []])
        f[0] += bool(c["survived"]); f[1] += 1
        if not c["survived"]:
            f[2].append(c["phase"])
print(json.dumps({"starts_survived": starts, "floor_steps": {k: f"{s}/{n}" for k, (s, n, _) in floor.items()},
                  "floor_steps_failed_phases": {k: v[2] for k, v in floor.items()}}))
PY
