#!/usr/bin/env bash
# Reproduces the shipped default model, models/jointdq-damage.pt, from scratch on the CPU:
#   1. renders the synthetic training sets (`jointdq synth --dataset`, all surfaces, distractors,
#      lighting and camera effects randomised): 400 frames at 960x540 into out/train-data and
#      500 frames at 1920x1080 into out/train-data-hd (phone video size),
#   2. trains the default architecture on both into out/train-default (checkpoints every epoch;
#      re-running this script resumes an interrupted run),
#   3. fine-tunes that model on frames like the ones `jointdq run` sees: 32 handheld sweeps of 12
#      frames with AprilTag scale markers on the slab (`jointdq synth --markers`, seeds 30001-30032,
#      the four surfaces in turn) and 300 more dataset frames with 1-3 markers in view (seed
#      40000), mixed with the first two sets, into out/train-default-ft (resumable the same way),
#   4. fine-tunes that again at a finer working size (1024 px instead of 768 px on the longer side,
#      the same data, into out/train-default-hr): small spalls seen from a 600-800 mm high sweep
#      are a few pixels wide at 768 px,
#   5. fine-tunes that once more with hard negatives added: 320 frames with extra stains (oil, rust,
#      water, mud), which the finer model took for damage, into out/train-default-stains,
#   6. fine-tunes that once more on 768 fresh frames (new seeds: dataset frames, frames with markers,
#      frames with extra stains, 24 sweeps with markers) with the Dice loss taken per damaged crop
#      and the damage crops centred on a region drawn uniformly (`--dice crop --damage-crops
#      region`), so small spalls weigh as much as large ones, into out/train-default-fresh; its
#      last epoch is kept (the small validation split's best F1 is noise-level),
#   7. calibrates the fine-tuned model's probability threshold (best pooled F1 on synthetic frames of
#      all surfaces, seeds from 800000) into models/jointdq-damage.pt, and evaluates that on the
#      held-out frames of the model card (seeds from 900000, 1920x1080), with bench/segment_eval.
# Needs a built tree (scripts/setup.sh). Environment: EPOCHS (default 40), MAX_HOURS (default
# 0: no limit), FT_EPOCHS (default 30), FT_MAX_HOURS (default 0), HR_EPOCHS (default 20),
# HR_MAX_HOURS (default 0), ST_EPOCHS (default 12), ST_MAX_HOURS (default 0), FR_EPOCHS (default
# 30), THREADS (default 0: all cores), JOINTDQ (the binary, default build/src/app/jointdq).
set -euo pipefail
cd "$(dirname "$0")/.."
jointdq=${JOINTDQ:-build/src/app/jointdq}
epochs=${EPOCHS:-40}
run=out/train-default
mkdir -p out

if [ ! -f out/train-data/scene.json ]; then
  "$jointdq" synth --dataset 400 --seed 1000 --width 960 --height 540 --out out/train-data
fi
if [ ! -f out/train-data-hd/scene.json ]; then
  "$jointdq" synth --dataset 500 --seed 5000 --width 1920 --height 1080 --out out/train-data-hd
fi
# train OUT WORKING_SIZE EPOCHS LR SEED MAX_HOURS [train options and data...]: one run of the
# default architecture, resumed from OUT/checkpoint when one is there.
train() {
  local out=$1 working_size=$2 epochs=$3 lr=$4 seed=$5 max_hours=$6
  shift 6
  local resume=()
  if [ -f "$out/checkpoint/state.json" ]; then resume=(--resume); fi
  "$jointdq" train "$@" --out "$out" "${resume[@]}" \
    --encoder resnet18 --width 32 --fpn-channels 64 --head-stride 2 \
    --working-size "$working_size" --crop 320 --epochs "$epochs" --batch 8 --steps 100 \
    --optimizer adamw --lr "$lr" --schedule cosine --positive-weight 2 --val-fraction 0.05 \
    --seed "$seed" --threads "${THREADS:-0}" --max-hours "$max_hours"
}
# The first four runs (models v2-v5) used one Dice over each step's crops and crops centred on a
# damage pixel; the last one (v6) the per-crop Dice and region-centred crops, today's defaults.
old_loss=(--dice batch --damage-crops pixel)
train "$run" 768 "$epochs" 2e-3 1 "${MAX_HOURS:-0}" "${old_loss[@]}" out/train-data out/train-data-hd

# Fine-tuning on sweep frames with markers in view: the markers' black-and-white squares and the
# sweep's camera heights and motion blur are what the first sets lack.
# render_sweeps ARRAY DIR FIRST LAST: handheld sweeps of 12 frames with markers, seeds FIRST..LAST,
# the four surfaces in turn, into DIR/sSEED (kept when already there); appends them to ARRAY.
render_sweeps() {
  local -n into=$1
  local surfaces=(sidewalk parking jpcp random) seed d
  mkdir -p "$2"
  for seed in $(seq "$3" "$4"); do
    d=$2/s$seed
    if [ ! -f "$d/scene.json" ]; then
      "$jointdq" synth --seed "$seed" --surface "${surfaces[$((seed % 4))]}" --frames 12 \
        --markers --out "$d" -q
      rm -f "$d/gt_mesh.ply"
    fi
    into+=("$d")
  done
}
sweeps=()
render_sweeps sweeps out/train-sweeps 30001 30032
if [ ! -f out/train-data-markers/scene.json ]; then
  "$jointdq" synth --dataset 300 --markers --seed 40000 --width 1920 --height 1080 \
    --out out/train-data-markers -q
fi
ft=out/train-default-ft
all_sets=(out/train-data out/train-data-hd out/train-data-markers "${sweeps[@]}")
train "$ft" 768 "${FT_EPOCHS:-30}" 1e-3 2 "${FT_MAX_HOURS:-0}" --init-from "$run/model.pt" \
  "${old_loss[@]}" "${all_sets[@]}"
# The same data at a finer working size, starting from the fine-tuned model.
hr=out/train-default-hr
train "$hr" 1024 "${HR_EPOCHS:-20}" 5e-4 2 "${HR_MAX_HOURS:-0}" --init-from "$ft/model.pt" \
  "${old_loss[@]}" "${all_sets[@]}"
# Hard negatives: 320 more frames with 4 extra stains each (oil, rust, water, mud, half of them
# across the joint), added to the same sets, starting from the finer model.
if [ ! -f out/train-data-stains/scene.json ]; then
  "$jointdq" synth --dataset 320 --extra-stains 4 --seed 60000 --width 1920 --height 1080 \
    --out out/train-data-stains -q
fi
st=out/train-default-stains
train "$st" 1024 "${ST_EPOCHS:-12}" 3e-4 3 "${ST_MAX_HOURS:-0}" --init-from "$hr/model.pt" \
  "${old_loss[@]}" "${all_sets[@]}" out/train-data-stains
# Fresh frames, none seen before, with a loss and crops that weigh small spalls like large ones:
# the mean recall per image counts a frame with one 15 mm spall as much as one with a 150 mm spall.
fresh=out/train-data-fresh
mkdir -p "$fresh"
if [ ! -f "$fresh/dataset/scene.json" ]; then
  "$jointdq" synth --dataset 240 --seed 70000 --width 1920 --height 1080 --out "$fresh/dataset" -q
fi
if [ ! -f "$fresh/markers/scene.json" ]; then
  "$jointdq" synth --dataset 120 --markers --seed 71000 --width 1920 --height 1080 \
    --out "$fresh/markers" -q
fi
if [ ! -f "$fresh/stains/scene.json" ]; then
  "$jointdq" synth --dataset 120 --extra-stains 4 --seed 72000 --width 1920 --height 1080 \
    --out "$fresh/stains" -q
fi
fresh_sets=("$fresh/dataset" "$fresh/markers" "$fresh/stains")
render_sweeps fresh_sets "$fresh" 32001 32024
fr=out/train-default-fresh
fr_epochs=${FR_EPOCHS:-30}
train "$fr" 1024 "$fr_epochs" 3e-4 6 0 --init-from "$st/model.pt" --dice crop \
  --damage-crops region "${fresh_sets[@]}"
mkdir -p models
"${SEGMENT_EVAL:-$(dirname "$jointdq")/../../bench/segment_eval}" --model "$fr/checkpoint/model.pt" \
  --calibrate models/jointdq-damage.pt --frames 6 --out out/segment-eval | tee out/segment-eval.txt
echo "models/jointdq-damage.pt updated"
