#!/usr/bin/env bash
# Reproduces the shipped default model, models/jointdq-damage.pt, from scratch on the CPU:
#   1. renders the synthetic training sets (`jointdq synth --dataset`, all surfaces, distractors,
#      lighting and camera effects randomised): 400 frames at 960x540 into out/train-data and
#      500 frames at 1920x1080 into out/train-data-hd (phone video size),
#   2. trains the default architecture on both into out/train-default (checkpoints every epoch;
#      re-running this script resumes an interrupted run),
#   3. calibrates the best model's probability threshold (best pooled F1 on synthetic frames of
#      all surfaces, seeds from 800000) into models/jointdq-damage.pt, and evaluates that on the
#      held-out frames of the model card (seeds from 900000, 1920x1080), with bench/segment_eval.
# Needs a built tree (scripts/setup.sh). Environment: EPOCHS (default 40), MAX_HOURS (default
# 0: no limit), THREADS (default 0: all cores), JOINTDQ (the binary, default build/src/app/jointdq).
set -euo pipefail
cd "$(dirname "$0")/.."
jointdq=${JOINTDQ:-build/src/app/jointdq}
epochs=${EPOCHS:-40}
run=out/train-default

if [ ! -f out/train-data/scene.json ]; then
  "$jointdq" synth --dataset 400 --seed 1000 --width 960 --height 540 --out out/train-data
fi
if [ ! -f out/train-data-hd/scene.json ]; then
  "$jointdq" synth --dataset 500 --seed 5000 --width 1920 --height 1080 --out out/train-data-hd
fi
resume=()
if [ -f "$run/checkpoint/state.json" ]; then resume=(--resume); fi
"$jointdq" train out/train-data out/train-data-hd --out "$run" "${resume[@]}" \
  --encoder resnet18 --width 32 --fpn-channels 64 --head-stride 2 --working-size 768 --crop 320 \
  --epochs "$epochs" --batch 8 --steps 100 --optimizer adamw --lr 2e-3 --schedule cosine \
  --positive-weight 2 --val-fraction 0.05 --seed 1 --threads "${THREADS:-0}" \
  --max-hours "${MAX_HOURS:-0}"
mkdir -p models
"${SEGMENT_EVAL:-$(dirname "$jointdq")/../../bench/segment_eval}" --model "$run/model.pt" \
  --calibrate models/jointdq-damage.pt --frames 6 --out out/segment-eval | tee out/segment-eval.txt
echo "models/jointdq-damage.pt updated"
