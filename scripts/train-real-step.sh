#!/usr/bin/env bash
# The default model's last training step, shared by scripts/train-default-model.sh (on all the
# real photos) and bench/real_kfold.sh (on all but one fold of them, so each fold is scored by a
# model that never saw it): fine-tune BASE on the synthetic sets mixed with real photos of
# spalled concrete, half of each step's crops from the real photos, with a wide scale range (a
# spall can fill half a photo) and the appearance randomised.
#
# Usage: scripts/train-real-step.sh OUT BASE REAL SEED SYNTH...
#   OUT   output folder (resumed when it holds a checkpoint)   BASE  jointdq model to start from
#   REAL  a folder with images/ + masks/ of real photos         SEED  seed of the run
# Environment: REAL_EPOCHS (12), REAL_STEPS (50), REAL_LR (3e-4), REAL_WEIGHT (0.5),
# REAL_ENCODER_LR_SCALE (1: the encoder at REAL_LR too; train --encoder-lr-scale), THREADS (0),
# JOINTDQ (build/src/app/jointdq). The model is OUT/checkpoint/model.pt (the last epoch: there
# is no validation split, every real photo is either trained on or scored).
set -euo pipefail
cd "$(dirname "$0")/.."
jointdq=${JOINTDQ:-build/src/app/jointdq}
out=$1 base=$2 real=$3 seed=$4
shift 4
synth=("$@")
real_weight=${REAL_WEIGHT:-0.5}
weights=()
for _ in "${synth[@]}"; do
  weights+=("$(awk -v w="$real_weight" -v k="${#synth[@]}" 'BEGIN { print (1 - w) / k }')")
done
weights+=("$real_weight")
resume=()
if [ -f "$out/checkpoint/state.json" ]; then resume=(--resume); fi
"$jointdq" train "${synth[@]}" "$real" --out "$out" "${resume[@]}" --init-from "$base" \
  --source-weights "$(IFS=,; echo "${weights[*]}")" --epochs "${REAL_EPOCHS:-12}" \
  --steps "${REAL_STEPS:-50}" --batch 8 --crop 320 --optimizer adamw --lr "${REAL_LR:-3e-4}" \
  --encoder-lr-scale "${REAL_ENCODER_LR_SCALE:-1}" \
  --schedule cosine --scale 0.35,1.4 --appearance 0.5 --positive-weight 2 --val-fraction 0 \
  --seed "$seed" --threads "${THREADS:-0}"
