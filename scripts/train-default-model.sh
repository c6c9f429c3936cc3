#!/usr/bin/env bash
# Reproduces the shipped default model, models/jointdq-damage.pt, from scratch on the CPU:
#   1. renders the synthetic training set (`jointdq synth --dataset`, all surfaces, distractors,
#      lighting and camera effects randomised) into out/train-data,
#   2. trains the default architecture on it into out/train-default (checkpoints every epoch;
#      re-running this script resumes an interrupted run),
#   3. copies the best model to models/jointdq-damage.pt.
# Needs a built tree (scripts/setup.sh). Environment: FRAMES (default 400), EPOCHS (default 12),
# MAX_HOURS (default 0: no limit), THREADS (default 0: all cores).
set -euo pipefail
cd "$(dirname "$0")/.."
jointdq=build/src/app/jointdq
frames=${FRAMES:-400}
epochs=${EPOCHS:-12}
data=out/train-data
run=out/train-default

if [ ! -f "$data/scene.json" ]; then
  "$jointdq" synth --dataset "$frames" --seed 1000 --width 960 --height 540 --out "$data"
fi
resume=()
if [ -f "$run/checkpoint/state.json" ]; then resume=(--resume); fi
"$jointdq" train "$data" --out "$run" "${resume[@]}" \
  --encoder resnet18 --width 32 --fpn-channels 64 --working-size 768 --crop 320 \
  --epochs "$epochs" --batch 8 --steps 100 --optimizer adamw --lr 2e-3 --schedule cosine --positive-weight 2 \
  --seed 1 --threads "${THREADS:-0}" --max-hours "${MAX_HOURS:-0}"
mkdir -p models
cp "$run/model.pt" models/jointdq-damage.pt
echo "models/jointdq-damage.pt updated"
