#!/usr/bin/env bash
# Scores the fold models of a bench/real_kfold.sh run again at other probability thresholds and
# picks one: each fold's held-out photos segmented by the fold model that never saw them, at
# every threshold given, and the folds pooled as in real_kfold.sh (mean recall and error per
# photo over the scored photos, F1 averaged over all the photos, pooled recall and error).
#
#   OUT=out/real-kfold bench/real_thresholds.sh T...
#
# Prints one line per threshold, then `chosen T`: the lowest threshold whose mean error is at
# most MAX_ERROR (0.30, the real-photo target) and so the most recall within that error; the
# highest one given when none is. SEGMENT_ARGS as for real_kfold.sh (the threshold is set here).
# A fold scored blended (real_kfold.sh's BLEND) is scored with the same blend.
set -euo pipefail
cd "$(dirname "$0")/.."
jointdq=${JOINTDQ:-build/src/app/jointdq}
out=${OUT:-out/real-kfold}
folds=${FOLDS:-5}
(($# > 0)) || { echo "usage: OUT=DIR bench/real_thresholds.sh T..." >&2; exit 1; }
for t in "$@"; do
  if ! [[ "$t" =~ ^0?\.[0-9]+$ ]] || [[ "$t" =~ ^0?\.0+$ ]]; then
    echo "real_thresholds: $t is no probability threshold between 0 and 1" >&2
    exit 1
  fi
done
read -r -a segment_opts <<<"${SEGMENT_ARGS:-}"
for ((k = 0; k < folds; ++k)); do
  if [ ! -f "$out/fold$k/run/done" ]; then
    echo "real_thresholds: no fold model $out/fold$k/run (run bench/real_kfold.sh)" >&2
    exit 1
  fi
done
for t in "$@"; do
  for ((k = 0; k < folds; ++k)); do
    f=$out/fold$k
    s=$out/thresholds/$t/fold$k
    rm -rf "$s"
    mkdir -p "$(dirname "$s")"
    model=$f/run/checkpoint/model.pt
    [ -f "$f/run/model-blend.pt" ] && model=$f/run/model-blend.pt  # real_kfold.sh's BLEND
    "$jointdq" segment "$f/test/images" --out "$s" --model "$model" \
      "${segment_opts[@]}" --threshold "$t" >"$s.log" 2>&1 || { cat "$s.log" >&2; exit 1; }
    "$jointdq" evaluate-2d --pred "$s" --gt "$f/test" --json "$s.json" >/dev/null
  done
done
node - "$out/thresholds" "$folds" "${MAX_ERROR:-0.30}" "$@" <<'EOF'
const fs = require("fs");
const { summarise, header, row } = require(`${process.cwd()}/bench/kfold_scores.cjs`);
const [dir, folds, maxError, ...given] = process.argv.slice(2);
const thresholds = given.sort((a, b) => Number(a) - Number(b));
let chosen = null;
console.log(header("threshold"));
for (const t of thresholds) {
  let images = [];
  for (let k = 0; k < Number(folds); ++k) {
    images = images.concat(JSON.parse(fs.readFileSync(`${dir}/${t}/fold${k}.json`)).images);
  }
  const s = summarise(images);
  console.log(row(t, s));
  if (chosen === null && s.error <= Number(maxError)) chosen = t;
}
console.log(`chosen ${chosen === null ? thresholds[thresholds.length - 1] : chosen}`);
EOF
