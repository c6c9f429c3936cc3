#!/usr/bin/env bash
# The reconstruction benchmark of docs/reconstruct.md: renders held-out synthetic joints
# (50 frames at 1920x1080 with AprilTag markers, one per surface; seeds the tests and the training
# data do not use), reconstructs each with `bench/reconstruct_eval synth` (mesh included, the
# true masks as colour-masked frames), and prints one table row per joint: frames registered,
# camera position RMS, rotation error, scale error, surface distance to gt_mesh.ply, damage area
# carried into 3D, time and peak memory. With COLMAP=1 it also runs COLMAP 3.8 on the first
# joint's frames in the same run and prints the sparse-stage speed ratio.
#
# Usage: bash bench/reconstruct_benchmark.sh [BUILD_DIR] [OUT_DIR]   (defaults: build, out/recon-bench)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
out=${2:-out/recon-bench}
mkdir -p "$out"
rows=()
for spec in sidewalk:7101 parking:7102 jpcp:7103; do
  surface=${spec%%:*}
  seed=${spec##*:}
  data="$out/$surface-$seed"
  if [ ! -f "$data/scene.json" ]; then
    "$build/src/app/jointdq" synth --surface "$surface" --seed "$seed" --frames 50 --markers \
      --width 1920 --height 1080 --out "$data" -q
  fi
  log="$out/$surface-$seed.log"
  /usr/bin/time -f "peak_rss_kb %M" "$build/bench/reconstruct_eval" synth "$data" "$out/$surface-$seed-recon" \
    --colors truth > "$log" 2>&1
  get() { grep -E "$1" "$log" | head -1; }
  reg=$(get '^frames registered' | sed -E 's/.*: ([0-9]+) \/ ([0-9]+)/\1\/\2/')
  pos=$(get '^camera position RMS' | sed -E 's/.*: ([0-9.]+) mm/\1/')
  rot=$(get '^rotation error' | sed -E 's/.*mean ([0-9.]+) deg, max ([0-9.]+) deg/\1 \/ \2/')
  scale=$(get '^scale:' | sed -E 's/.*error ([-0-9.]+) %.*/\1/')
  acc=$(get '^surface accuracy' | sed -E 's/.*median ([0-9.]+) mm, p90 ([0-9.]+) mm.*/\1 \/ \2/')
  comp=$(get '^surface completeness' | sed -E 's/.*: ([0-9.]+) % within 1 mm.*/\1/')
  dmg=$(get '^damage area' | sed -E 's/.*red rule [0-9.]+ mm2 \(([-+0-9.]+) %\).*/\1/')
  total=$(get '^time \(s\)' | sed -E 's/.* total ([0-9.]+).*/\1/')
  rss=$(get '^peak_rss_kb' | awk '{printf "%.2f", $2 / 1048576}')
  rows+=("| $surface (seed $seed) | $reg | $pos mm | $rot deg | $scale % | $acc mm | $comp % | $dmg % | $total s | $rss GB |")
done
echo
echo "| joint | registered | camera RMS | rotation mean / max | scale error | surface median / p90 | truth within 1 mm | damage area (true masks) | time | peak memory |"
echo "|---|---|---|---|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
if [ "${COLMAP:-0}" = 1 ]; then
  data="$out/sidewalk-7101"
  "$build/bench/reconstruct_eval" compare "$data" "$out/compare" --no-dense 1 > "$out/compare.log" 2>&1
  echo
  grep -E "^registered|^sparse stage" "$out/compare.log"
fi
