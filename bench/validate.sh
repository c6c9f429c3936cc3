#!/usr/bin/env bash
# The paper's Tables 2 and 3 for `jointdq run` on held-out synthetic joints (docs/report.md):
# renders K joints over the four surfaces (50 frames 1920x1080 video with AprilTag markers,
# seeds 7201..), inspects each video with `jointdq run` exactly as a user would (the markers'
# printed sizes given, no intrinsics), and compares the result with the exact ground truth.
#
#   bench/validate.sh [K] [OUT_DIR]        (defaults: 8 joints, out/validate)
#   TRUTH_MASKS=1 bench/validate.sh ...    the same with the true 2D masks in place of the model's,
#                                          to separate the 3D stage's losses from segmentation's
#   JOINTDQ_MODEL=PATH bench/validate.sh ...  inspects with this segmentation model instead of the
#                                          default (a candidate model, end to end)
#   JOINTDQ_RUN_ARGS="--working-size 1280" bench/validate.sh ...  passes these options on to
#                                          every `jointdq run`
# Needs a Release build in build/ (scripts/setup.sh or scripts/test.sh) or JOINTDQ_BUILD=dir.
set -euo pipefail
cd "$(dirname "$0")/.."
k=${1:-8}
out=${2:-out/validate}
build=${JOINTDQ_BUILD:-build}
jointdq=$build/src/app/jointdq
eval_bin=$build/bench/validate_eval
surfaces=(sidewalk parking jpcp random)
mkdir -p "$out"
pairs=()
for ((i = 0; i < k; i++)); do
  seed=$((7201 + i))
  surface=${surfaces[$((i % 4))]}
  synth=$out/v$seed
  report=$out/r$seed${TRUTH_MASKS:+t}
  if [ ! -f "$synth/scene.json" ] || [ ! -f "$synth/video.mp4" ]; then
    "$jointdq" synth --out "$synth" --seed "$seed" --surface "$surface" --frames 50 --markers \
      --video -q
  fi
  sizes=$(grep -o '"id": *[0-9]*\|"size_mm": *[0-9.e+-]*' "$synth/scene.json" |
    paste - - | sed -E 's/"id": *([0-9]+)\s+"size_mm": *([0-9.e+-]+)/--marker-size \1:\2/' |
    tr '\n' ' ')
  # shellcheck disable=SC2086
  "$jointdq" run "$synth/video.mp4" --out "$report" $sizes ${JOINTDQ_MODEL:+--model "$JOINTDQ_MODEL"} ${JOINTDQ_RUN_ARGS:-} -q
  if [ -n "${TRUTH_MASKS:-}" ]; then
    "$eval_bin" paint-truth "$synth" "$report"
    # shellcheck disable=SC2086
    "$jointdq" run "$synth/video.mp4" --out "$report" $sizes ${JOINTDQ_MODEL:+--model "$JOINTDQ_MODEL"} ${JOINTDQ_RUN_ARGS:-} -q
  fi
  pairs+=("$synth" "$report")
done
"$eval_bin" "${pairs[@]}" --json "$out/validate${TRUTH_MASKS:+_truth}.json"
