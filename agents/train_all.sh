#!/usr/bin/env bash
# Train every shipped agent into agents/<algo>/<env id>/ (two runs at a time on a 2-core machine).
# Usage: bash agents/train_all.sh [PYTHON]   — logs go to agents/<algo>/<env id>/train.log
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${1:-.venv/bin/python}
runs=()
for task in Hover Track; do
  for vehicle in Hexacopter TiltQuad Helicopter; do
    runs+=("ppo rwvtol/${vehicle}-${task}-v0")
  done
done
runs+=("sac rwvtol/Hexacopter-Hover-v0" "sac rwvtol/TiltQuad-Hover-v0")
train_one() {
  local algo=$1 env=$2 out="agents/$1/$2"
  mkdir -p "$out"
  "$PY" train.py --algo "$algo" --env "$env" --out "$out" --no-progress-bar > "$out/train.log" 2>&1
  rm -rf "$out/checkpoints" "$out"/events.out.tfevents.*  # resumable snapshots and tensorboard logs are not shipped
}
export -f train_one
export PY
printf '%s\n' "${runs[@]}" | xargs -P 2 -L 1 bash -c 'train_one $0 $1'
