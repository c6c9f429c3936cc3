#!/usr/bin/env bash
# Reproduces the default model v11 on the CPU (a GPU is used when libtorch has one; none is needed):
#   1. renders the synthetic training sets (`jointdq synth --dataset`, all surfaces, distractors,
#      lighting and camera effects randomised), all at 1920x1080 (phone video size): 260 frames
#      into out/train-data-hd, 200 with four extra stains each (oil, rust, water, mud: hard
#      negatives) into out/train-data-stains, 80 with AprilTag scale markers in view into
#      out/train-data-markers,
#   2. trains a MobileNetV3 encoder started from COCO weights (the backbone of a CenterNet
#      detector, models/pretrained, imported from the pinned npm package by scripts/setup.sh)
#      under the FPN decoder and damage head on those frames with the paper's staged schedule
#      (heads, then the stride-16 and -32 stages, then everything at lr / 10), the encoder at a
#      tenth of the decoder's learning rate, over 24 epochs, crops rescaled 0.35-1.4x and their
#      look randomised, into out/train-v11-synth,
#   3. fine-tunes that on the same frames mixed with the 22 real photos of spalled concrete in
#      data/real-spalling (half of each step's crops; the encoder at a tenth of the learning
#      rate), scripts/train-real-step.sh, into out/train-v11-real,
#   4. blends steps 2 and 3 in weight space, 0.3 x step 2 + 0.7 x step 3 (`jointdq
#      average-models`: the blend keeps most of what the real photos taught and errs less on
#      them than step 3 alone), into out/train-v11-real/model-blend.pt,
#   5. calibrates the probability threshold (best pooled F1 on synthetic frames, seeds from
#      800000) for the probabilities averaged at 1024 and ALSO_SIZE (768) px, writes the blend
#      with both into models/jointdq-damage.pt and evaluates it on the model card's held-out
#      synthetic frames (bench/segment_eval),
#   6. measures the recipe on real photos it was not trained on: bench/real_kfold.sh repeats
#      steps 3 and 4 five times, each without one fifth of the photos (two folds at a time, one
#      thread each), and scores the held-out fifth at the same threshold and sizes,
#   7. within the synthetic calibration's flat top, lets the held-out real photos choose the
#      threshold (bench/real_thresholds.sh) and writes the model again with it.
# Re-running resumes an interrupted step and skips finished ones. Needs a built tree and the
# imported weights (scripts/setup.sh). Environment: SYNTH_EPOCHS (24), BLEND (0.7: step 3's
# weight), ALSO_SIZE (768; 0: one pass at 1024 px), THREADS (0: all cores), JOINTDQ (the
# binary, default build/src/app/jointdq), and train-real-step.sh's REAL_* (REAL_ENCODER_LR_SCALE
# defaults to 0.1 here).
set -euo pipefail
cd "$(dirname "$0")/.."
jointdq=${JOINTDQ:-build/src/app/jointdq}
export JOINTDQ=$jointdq
mkdir -p out

render() {  # render DIR ARGS...: one synthetic set, kept when already there
  local dir=$1
  shift
  [ -f "$dir/scene.json" ] || "$jointdq" synth "$@" --width 1920 --height 1080 --out "$dir" -q
}
render out/train-data-hd --dataset 260 --seed 5000
render out/train-data-stains --dataset 200 --extra-stains 4 --seed 60000
render out/train-data-markers --dataset 80 --markers --seed 40000
synth=(out/train-data-hd out/train-data-stains out/train-data-markers)

pretrained=models/pretrained/mobilenetv3-coco.pt
[ -f "$pretrained" ] || bash scripts/import-pretrained.sh "$jointdq"
run=out/train-v11-synth
resume=()
if [ -f "$run/checkpoint/state.json" ]; then resume=(--resume); fi
"$jointdq" train "${synth[@]}" --out "$run" "${resume[@]}" \
  --encoder mobilenetv3 --pretrained "$pretrained" --encoder-lr-scale 0.1 --fpn-channels 64 \
  --head-stride 2 --working-size 1024 --crop 320 --batch 8 --steps 100 \
  --epochs "${SYNTH_EPOCHS:-24}" --optimizer adamw --lr 1e-3 --schedule paper --scale 0.35,1.4 \
  --appearance 0.5 --positive-weight 2 --val-fraction 0.05 --seed 1 --threads "${THREADS:-0}"

export REAL_ENCODER_LR_SCALE=${REAL_ENCODER_LR_SCALE:-0.1}
blend=${BLEND:-0.7}
real=out/train-v11-real
if [ ! -f "$real/done" ]; then
  bash scripts/train-real-step.sh "$real" "$run/checkpoint/model.pt" data/real-spalling 7 \
    "${synth[@]}"
  touch "$real/done"
fi
model=$real/model-blend.pt
"$jointdq" average-models "$run/checkpoint/model.pt" "$real/checkpoint/model.pt" \
  --weight "$blend" --out "$model"

mkdir -p models
"${SEGMENT_EVAL:-$(dirname "$jointdq")/../../bench/segment_eval}" \
  --model "$model" --calibrate models/jointdq-damage.pt --frames 6 \
  --also-working-size "${ALSO_SIZE:-768}" --out out/segment-eval | tee out/segment-eval.txt
echo "models/jointdq-damage.pt updated"

# Real photos the model was not trained on: the same step 3 and blend per fold, at the shipped
# threshold.
# The folds train two at a time, one thread each (about 1.4x faster on 2 cores than one after
# the other on both); a last pass, with every fold trained, scores them all and sums them up.
threshold=$(sed -n 's/^threshold \([0-9.]*\) written to.*/\1/p' out/segment-eval.txt)
kfold() {  # kfold FOLDS THREADS: bench/real_kfold.sh on those folds at the shipped threshold
  THRESHOLD=$threshold BLEND=$blend SEGMENT_ARGS="--also-working-size ${ALSO_SIZE:-768}" \
    BASE="$run/checkpoint/model.pt" SYNTH="${synth[*]}" OUT=out/real-kfold FOLD_LIST="$1" \
    THREADS=$2 bash bench/real_kfold.sh
}
kfold "0 2 4" 1 >out/real-kfold-a.txt 2>&1 &
first=$!
kfold "1 3" 1 >out/real-kfold-b.txt 2>&1 &
second=$!
wait "$first" || { cat out/real-kfold-a.txt >&2; exit 1; }
wait "$second" || { cat out/real-kfold-b.txt >&2; exit 1; }
kfold "0 1 2 3 4" "${THREADS:-0}" | tee out/real-kfold.txt

# The synthetic calibration's F1 is flat over a range of thresholds (v11: 0.903 from 0.40 to
# 0.55). Within that range the real photos choose: the lowest threshold whose error on the
# photos the fold models never saw stays within 30 %, the most recall within the real-photo
# target's error. The model is written again with it and scored on the held-out synthetic frames.
plateau=$(awk '
  /^calibration/ { on = 1; next }
  on && NF == 4 { t[NR] = $1; f[NR] = $4; if ($4 > best) best = $4; next }
  { on = 0 }
  END { for (i in t) if (f[i] >= best - 0.001) print t[i] }' out/segment-eval.txt | sort -un |
  tr '\n' ' ')
# shellcheck disable=SC2086
SEGMENT_ARGS="--also-working-size ${ALSO_SIZE:-768}" OUT=out/real-kfold \
  bash bench/real_thresholds.sh $plateau | tee out/real-thresholds.txt
chosen=$(sed -n 's/^chosen \([0-9.]*\)$/\1/p' out/real-thresholds.txt)
if [ "$chosen" != "$threshold" ]; then
  "${SEGMENT_EVAL:-$(dirname "$jointdq")/../../bench/segment_eval}" \
    --model "$model" --calibrate models/jointdq-damage.pt --threshold "$chosen" \
    --frames 6 --also-working-size "${ALSO_SIZE:-768}" --out out/segment-eval-chosen |
    tee out/segment-eval-chosen.txt
  echo "models/jointdq-damage.pt written again with threshold $chosen (the real photos' choice)"
fi
