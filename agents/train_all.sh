#!/usr/bin/env bash
# Train the shipped agents into agents/<algo>/<env id>/, two runs at a time on a 2-core machine.
# Usage: bash agents/train_all.sh [ALGO:ENV_ID ...]   (default: every shipped agent)
# Each run logs to agents/<algo>/<env id>/train.log; PYTHON overrides the interpreter (default .venv/bin/python).
set -euo pipefail
cd "$(dirname "$0")/.."
export PY=${PYTHON:-.venv/bin/python}
if [ "$#" -gt 0 ]; then
  runs=("$@")
else
  runs=()
  for task in Hover Track; do
    for vehicle in Hexacopter TiltQuad Helicopter; do
      runs+=("ppo:rwvtol/${vehicle}-${task}-v0")
    done
  done
  runs+=("sac:rwvtol/Hexacopter-Hover-v0" "sac:rwvtol/TiltQuad-Hover-v0")
fi
train_one() {
  local algo=${1%%:*} env=${1#*:}
  local out="agents/$algo/$env"
  rm -rf "$out" && mkdir -p "$out"
  if "$PY" train.py --algo "$algo" --env "$env" --out "$out" --no-progress-bar > "$out/train.log" 2>&1; then
    rm -rf "$out/checkpoints" "$out"/events.out.tfevents.*  # resume snapshots and tensorboard logs are not shipped
  else
    echo "FAILED $algo $env (see $out/train.log)"
  fi
}
export -f train_one
printf '%s\n' "${runs[@]}" | xargs -P 2 -I{} bash -c 'train_one {}'
