#!/usr/bin/env bash
# The paper's Tables 2 and 3 for `jointdq run` on held-out synthetic joints (docs/report.md):
# renders K joints over the four surfaces (50 frames 1920x1080 video with AprilTag markers,
# seeds 7201..), inspects each video with `jointdq run` exactly as a user would (the markers'
# printed sizes given, no intrinsics), and compares the result with the exact ground truth.
#
#   bench/validate.sh [K] [OUT_DIR]        (defaults: 8 joints, out/validate; K up to 12)
#     joints 1-8 are seeds 7201-7208 over the four surfaces, filmed along the joint from
#     300-800 mm; joints 9-12 are the harder sweeps: 7209 weaving across the joint (+-100 mm),
#     7210 one-sided (the camera 250 mm beside the joint), 7211 from 780-820 mm, and 7218,
#     whose damage is 75 mm2 in all
#   TRUTH_MASKS=1 bench/validate.sh ...    the same with the true 2D masks in place of the model's,
#                                          to separate the 3D stage's losses from segmentation's
#   JOINTDQ_MODEL=PATH bench/validate.sh ...  inspects with this segmentation model instead of the
#                                          default (a candidate model, end to end)
#   JOINTDQ_RUN_ARGS="--working-size 1280" bench/validate.sh ...  passes these options on to
#                                          every `jointdq run`
#   FROM=9 bench/validate.sh 12 ...        inspects joints 9-12 only; 1-8 are evaluated from
#                                          their reports of an earlier run
# Needs a Release build in build/ (scripts/setup.sh or scripts/test.sh) or JOINTDQ_BUILD=dir.
set -euo pipefail
cd "$(dirname "$0")/.."
k=${1:-8}
out=${2:-out/validate}
build=${JOINTDQ_BUILD:-build}
jointdq=$build/src/app/jointdq
eval_bin=$build/bench/validate_eval
surfaces=(sidewalk parking jpcp random)
# Joints 9-12: seed, surface and sweep.
extra_seeds=(7209 7210 7211 7218)
extra_surfaces=(sidewalk parking jpcp parking)
extra_sweeps=("--weave-mm 100" "--side-mm 250" "--min-height-mm 780 --max-height-mm 820" "")
if ((k > 12)); then
  echo "validate.sh: at most 12 joints" >&2
  exit 2
fi
mkdir -p "$out"
# Renders joint SEED (SURFACE, SWEEP options) into SYNTH if missing and inspects its video into
# REPORT.
inspect() {
  local seed=$1 surface=$2 sweep=$3 synth=$4 report=$5 sizes
  if [ ! -f "$synth/scene.json" ] || [ ! -f "$synth/video.mp4" ]; then
    # shellcheck disable=SC2086
    "$jointdq" synth --out "$synth" --seed "$seed" --surface "$surface" --frames 50 --markers \
      --video $sweep -q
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
}
pairs=()
for ((i = 0; i < k; i++)); do
  seed=$((7201 + i))
  surface=${surfaces[$((i % 4))]}
  sweep=""
  if ((i >= 8)); then
    seed=${extra_seeds[$((i - 8))]}
    surface=${extra_surfaces[$((i - 8))]}
    sweep=${extra_sweeps[$((i - 8))]}
  fi
  synth=$out/v$seed
  report=$out/r$seed${TRUTH_MASKS:+t}
  pairs+=("$synth" "$report")
  # Joints before FROM are evaluated from an earlier run's reports.
  if ((i + 1 >= ${FROM:-1})); then
    inspect "$seed" "$surface" "$sweep" "$synth" "$report"
  fi
done
"$eval_bin" "${pairs[@]}" --json "$out/validate${TRUTH_MASKS:+_truth}.json"
