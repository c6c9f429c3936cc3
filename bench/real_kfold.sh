#!/usr/bin/env bash
# The segmentation model on real concrete, measured only on photos it was not trained on: k-fold
# cross-validation over data/real-spalling (22 real photos of spalls with masks).
#
#   bash bench/real_kfold.sh                   # the default model's last step, 5 folds
#   FOLDS=5 BASE=out/v7-synth/model.pt SYNTH="out/train-data-hd" bash bench/real_kfold.sh
#
# Fold k holds out the photos whose index in name order is k modulo FOLDS. For each fold it
# fine-tunes BASE (a jointdq model; the recipe of scripts/train-default-model.sh's real-photo
# step) on the other photos mixed with the synthetic sets SYNTH, segments the held-out photos
# with the fold's model, and scores them (`jointdq evaluate-2d`). It prints each fold and the
# pooled held-out result: mean recall and error per image (images with damage), pooled over
# pixels, and F1 - and the same for BASE itself on all photos, untrained on any of them.
#
# Environment: FOLDS (5), BASE (default: out/v7-synth/model.pt), SYNTH (synthetic data folders,
# default out/train-data-hd), EPOCHS (8), STEPS (60), LR (3e-4), REAL_WEIGHT (share of crops from
# real photos, default 0.5), OUT (out/real-kfold), THREADS (0), JOINTDQ (build/src/app/jointdq),
# EXTRA (more `jointdq train` options). Re-running resumes finished folds.
set -euo pipefail
cd "$(dirname "$0")/.."
jointdq=${JOINTDQ:-build/src/app/jointdq}
folds=${FOLDS:-5}
base=${BASE:-out/v7-synth/model.pt}
read -r -a synth <<<"${SYNTH:-out/train-data-hd}"
out=${OUT:-out/real-kfold}
real=data/real-spalling
real_weight=${REAL_WEIGHT:-0.5}
read -r -a extra <<<"${EXTRA:-}"
[ -f "$base" ] || { echo "real_kfold: no base model $base" >&2; exit 1; }
mkdir -p "$out"

mapfile -t names < <(ls "$real/images" | sort)
n=${#names[@]}
weights=()
for _ in "${synth[@]}"; do weights+=("$(awk -v w="$real_weight" -v k="${#synth[@]}" 'BEGIN{print (1-w)/k}')"); done
weights+=("$real_weight")
weight_list=$(IFS=,; echo "${weights[*]}")

# The base model on every photo (none of them seen by it).
if [ ! -f "$out/base/scores.json" ]; then
  "$jointdq" segment "$real/images" --out "$out/base/seg" --model "$base" >/dev/null
  "$jointdq" evaluate-2d --pred "$out/base/seg" --gt "$real" --json "$out/base/scores.json" >/dev/null
fi

for ((k = 0; k < folds; ++k)); do
  f=$out/fold$k
  [ -f "$f/scores.json" ] && continue
  rm -rf "$f/train" "$f/test"
  mkdir -p "$f/train/images" "$f/train/masks" "$f/test/images" "$f/test/masks"
  for ((i = 0; i < n; ++i)); do
    name=${names[$i]}
    stem=${name%.*}
    part=train
    if ((i % folds == k)); then part=test; fi
    ln -sf "$PWD/$real/images/$name" "$f/$part/images/$name"
    ln -sf "$PWD/$real/masks/$stem.png" "$f/$part/masks/$stem.png"
  done
  resume=()
  if [ -f "$f/run/checkpoint/state.json" ]; then resume=(--resume); fi
  "$jointdq" train "${synth[@]}" "$f/train" --out "$f/run" "${resume[@]}" --init-from "$base" \
    --source-weights "$weight_list" --epochs "${EPOCHS:-8}" --steps "${STEPS:-60}" \
    --lr "${LR:-3e-4}" --schedule cosine --scale 0.35,1.4 --appearance 0.5 \
    --val-fraction 0 --seed $((k + 11)) --threads "${THREADS:-0}" "${extra[@]}"
  # The last epoch is the fold's model (no validation split: every held-out photo is scored).
  "$jointdq" segment "$f/test/images" --out "$f/seg" --model "$f/run/checkpoint/model.pt" >/dev/null
  "$jointdq" evaluate-2d --pred "$f/seg" --gt "$f/test" --json "$f/scores.json" >/dev/null
done

node - "$out" "$folds" <<'EOF'
const fs = require("fs");
const [out, folds] = [process.argv[2], Number(process.argv[3])];
function summarise(images) {
  let r = 0, e = 0, f1 = 0, n = 0, tp = 0, fp = 0, fn = 0;
  for (const im of images) {
    tp += im.tp_px; fp += im.fp_px; fn += im.fn_px; f1 += im.f1;
    if (im.recall !== null) { r += im.recall; e += im.error; ++n; }
  }
  return { images: images.length, scored: n, recall: r / n, error: e / n, f1: f1 / images.length,
           pooled_recall: tp / (tp + fn), pooled_error: fp / (tp + fn) };
}
const pct = (v) => (100 * v).toFixed(1).padStart(6) + " %";
const row = (label, s) => console.log(
  `${label.padEnd(22)} ${String(s.scored).padStart(3)}/${String(s.images).padEnd(3)}` +
  `${pct(s.recall)} ${pct(s.error)} ${s.f1.toFixed(3).padStart(7)} ${pct(s.pooled_recall)} ${pct(s.pooled_error)}`);
console.log(`${"".padEnd(22)} scored   recall    error      F1  pooled R  pooled E`);
const base = JSON.parse(fs.readFileSync(`${out}/base/scores.json`)).images;
row("base, all photos", summarise(base));
let held = [];
for (let k = 0; k < folds; ++k) {
  const imgs = JSON.parse(fs.readFileSync(`${out}/fold${k}/scores.json`)).images;
  row(`fold ${k} held out`, summarise(imgs));
  held = held.concat(imgs);
}
const s = summarise(held);
row(`all ${folds} folds held out`, s);
fs.writeFileSync(`${out}/summary.json`, JSON.stringify({ base: summarise(base), held_out: s }, null, 1) + "\n");
EOF
