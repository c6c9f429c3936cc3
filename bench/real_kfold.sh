#!/usr/bin/env bash
# The segmentation model on real concrete, measured only on photos it was not trained on: k-fold
# cross-validation over data/real-spalling (22 real photos of spalls with masks).
#
#   bash bench/real_kfold.sh                   # the default model's last step, 5 folds
#   FOLDS=5 BASE=run/model.pt SYNTH="out/train-data-hd" OUT=out/kfold-b bash bench/real_kfold.sh
#
# Fold k holds out the photos whose index in name order is k modulo FOLDS. For each fold it
# fine-tunes BASE (a jointdq model; the recipe of scripts/train-default-model.sh's real-photo
# step) on the other photos mixed with the synthetic sets SYNTH, segments the held-out photos
# with the fold's model, and scores them (`jointdq evaluate-2d`). It prints each fold and the
# pooled held-out result: mean recall and error per image (images with damage), pooled over
# pixels, and F1 - and the same for BASE itself on all photos, untrained on any of them.
#
# Environment: FOLDS (5), BASE (default: out/train-v7-synth/checkpoint/model.pt, the default
# model's step before the real photos), SYNTH (synthetic data folders, default those of
# scripts/train-default-model.sh), OUT (out/real-kfold), JOINTDQ (build/src/app/jointdq); the
# training step reads REAL_EPOCHS, REAL_STEPS, REAL_LR, REAL_ENCODER_LR_SCALE, REAL_WEIGHT and
# THREADS. THRESHOLD
# segments at that probability threshold (default: each model's own), SEGMENT_ARGS adds options to
# every `jointdq segment` (e.g. "--also-working-size 768", the shipped model's second size: the
# fold models are training outputs and carry none). BLEND (e.g. 0.85, as the default model's
# recipe) scores each fold's model blended with BASE in weight space (`jointdq average-models
# BASE FOLD_MODEL --weight BLEND`) instead of the fold's model alone. FOLD_LIST ("3 4") trains
# and scores only those folds; the summary covers the folds scored so far and names the missing
# ones. Two folds train about 1.4x faster side by side with THREADS=1 each than one after the
# other with two threads:
#   FOLD_LIST="0 2 4" THREADS=1 bash bench/real_kfold.sh & FOLD_LIST="1 3" THREADS=1 bash bench/real_kfold.sh
# Re-running resumes unfinished folds, keeps finished ones and scores them again.
set -euo pipefail
cd "$(dirname "$0")/.."
jointdq=${JOINTDQ:-build/src/app/jointdq}
folds=${FOLDS:-5}
base=${BASE:-out/train-v7-synth/checkpoint/model.pt}
read -r -a synth <<<"${SYNTH:-out/train-data-hd out/train-data-stains out/train-data-markers}"
out=${OUT:-out/real-kfold}
real=data/real-spalling
[ -f "$base" ] || { echo "real_kfold: no base model $base" >&2; exit 1; }

mapfile -t names < <(ls "$real/images" | sort)
n=${#names[@]}

read -r -a segment_opts <<<"${SEGMENT_ARGS:-}"
if [ -n "${THRESHOLD:-}" ]; then segment_opts+=(--threshold "$THRESHOLD"); fi

# A bad BLEND would otherwise surface only after the first fold's training.
if [ -n "${BLEND:-}" ] && ! awk -v w="$BLEND" 'BEGIN { exit !(w ~ /^[0-9.]+$/ && w + 0 <= 1) }'; then
  echo "real_kfold: BLEND=$BLEND is no weight between 0 and 1" >&2
  exit 1
fi

read -r -a fold_list <<<"${FOLD_LIST:-$(seq -s ' ' 0 $((folds - 1)))}"
for k in "${fold_list[@]}"; do
  if ! [[ "$k" =~ ^[0-9]+$ ]] || ((k >= folds)); then
    echo "real_kfold: FOLD_LIST: $k is no fold of 0..$((folds - 1))" >&2
    exit 1
  fi
done

mkdir -p "$out"

# The base model on every photo (none of them seen by it), into a private folder first: runs
# of other folds may be reading the last one. When a run beside this one has just put its own
# there (the same model, the same scores), this one's is dropped rather than moved inside it.
tmp_base=$out/base.tmp-$$
rm -rf "$tmp_base"
"$jointdq" segment "$real/images" --out "$tmp_base/seg" --model "$base" "${segment_opts[@]}" >/dev/null
"$jointdq" evaluate-2d --pred "$tmp_base/seg" --gt "$real" --json "$tmp_base/scores.json" >/dev/null
rm -rf "$out/base"
mv -T "$tmp_base" "$out/base" 2>/dev/null || rm -rf "$tmp_base"

for k in "${fold_list[@]}"; do
  f=$out/fold$k
  rm -rf "$f/train" "$f/test" "$f/seg"
  mkdir -p "$f/train/images" "$f/train/masks" "$f/test/images" "$f/test/masks"
  for ((i = 0; i < n; ++i)); do
    name=${names[$i]}
    stem=${name%.*}
    part=train
    if ((i % folds == k)); then part=test; fi
    ln -sf "$PWD/$real/images/$name" "$f/$part/images/$name"
    ln -sf "$PWD/$real/masks/$stem.png" "$f/$part/masks/$stem.png"
  done
  if [ ! -f "$f/run/done" ]; then
    JOINTDQ=$jointdq bash scripts/train-real-step.sh "$f/run" "$base" "$f/train" $((k + 11)) \
      "${synth[@]}"
    touch "$f/run/done"
  fi
  # The last epoch is the fold's model (no validation split: every held-out photo is scored),
  # blended with BASE when BLEND is set (into run/model-blend.pt, which real_thresholds.sh uses).
  model=$f/run/checkpoint/model.pt
  rm -f "$f/run/model-blend.pt"
  if [ -n "${BLEND:-}" ]; then
    "$jointdq" average-models "$base" "$model" --weight "$BLEND" --out "$f/run/model-blend.pt" \
      >/dev/null
    model=$f/run/model-blend.pt
  fi
  "$jointdq" segment "$f/test/images" --out "$f/seg" --model "$model" \
    "${segment_opts[@]}" >/dev/null
  "$jointdq" evaluate-2d --pred "$f/seg" --gt "$f/test" --json "$f/scores.json" >/dev/null
done

node - "$out" "$folds" <<'EOF'
const fs = require("fs");
const [out, folds] = [process.argv[2], Number(process.argv[3])];
const { summarise, header, row: format } = require(`${process.cwd()}/bench/kfold_scores.cjs`);
const row = (label, s) => console.log(format(label, s));
console.log(header(""));
const base = JSON.parse(fs.readFileSync(`${out}/base/scores.json`)).images;
row("base, all photos", summarise(base));
let held = [], done = [], missing = [];
for (let k = 0; k < folds; ++k) {
  const file = `${out}/fold${k}/scores.json`;
  if (!fs.existsSync(file)) { missing.push(k); continue; }
  const imgs = JSON.parse(fs.readFileSync(file)).images;
  row(`fold ${k} held out`, summarise(imgs));
  held = held.concat(imgs);
  done.push(k);
}
if (done.length === 0) { console.log("no fold scored yet"); process.exit(0); }
const s = summarise(held);
row(missing.length ? `folds ${done.join(",")} held out` : `all ${folds} folds held out`, s);
if (missing.length) console.log(`not scored yet: fold ${missing.join(", ")}`);
fs.writeFileSync(`${out}/summary.json`, JSON.stringify(
  { base: summarise(base), held_out: s, folds: done, missing }, null, 1) + "\n");
EOF
