#!/usr/bin/env bash
# Phone videos as phones record them, each through `jointdq run`: made with ffmpeg from one
# synthetic joint, so every variant shows the same joint with the same true JDI.
#
#   bash bench/phone_videos.sh [OUT]        # OUT: out/phone-videos
#
# Variants: the plain H.264 video synth writes (30 fps, landscape); portrait (the same pixels
# stored with rotation metadata 90, as a phone held upright records them); HEVC (libx265, the
# iPhone default); 4K at 60 fps (scaled to 3840x2160, frames repeated to 60 fps); variable frame
# rate (timestamps jittered, passed through); an AAC audio track; and all of these at once. It
# prints, per variant: exit code, frames registered, the keyframes' size, the rotation jointdq
# recorded, JDI, |JDI - plain JDI|, the true JDI, and seconds. JOINTDQ (build/src/app/jointdq),
# FRAMES (32), WIDTH x HEIGHT (960 x 540), SEED (11), VARIANTS (all of them, plain first).
set -euo pipefail
cd "$(dirname "$0")/.."
jointdq=${JOINTDQ:-build/src/app/jointdq}
out=${1:-out/phone-videos}
frames=${FRAMES:-32}
width=${WIDTH:-960}
height=${HEIGHT:-540}
seed=${SEED:-11}
mkdir -p "$out"

if [ ! -f "$out/joint/video.mp4" ]; then
  "$jointdq" synth --out "$out/joint" --seed "$seed" --surface parking --frames "$frames" \
    --width "$width" --height "$height" --markers --video -q
fi
sizes=$(node -e '
  const s = require(process.argv[1]);
  console.log(s.markers.map((m) => `--marker-size ${m.id}:${m.size_mm}`).join(" "));
' "$PWD/$out/joint/scene.json")
truth=$(node -e 'console.log(require(process.argv[1]).ground_truth.jdi_percent.toFixed(2))' \
  "$PWD/$out/joint/scene.json" 2>/dev/null || echo "?")

src=$out/joint/video.mp4
ff() { ffmpeg -loglevel error -y "$@"; }
v=$out/videos
mkdir -p "$v"
cp "$src" "$v/plain.mp4"
# A phone held upright stores the sensor's landscape pixels and a 90 degree rotation.
ff -i "$src" -c copy -metadata:s:v:0 rotate=90 "$v/portrait.mp4"
ff -i "$src" -c:v libx265 -x265-params log-level=error -crf 18 -tag:v hvc1 "$v/hevc.mp4"
ff -i "$src" -vf "scale=3840:2160:flags=bicubic,fps=60" -c:v libx264 -crf 18 "$v/4k60.mp4"
# Variable frame rate: every third frame 40 % late, the timestamps kept as they are.
ff -i "$src" -vf "setpts='(N+0.4*eq(mod(N,3),1))/(30*TB)'" -fps_mode passthrough -c:v libx264 \
  -crf 18 "$v/vfr.mp4"
ff -i "$src" -f lavfi -i "sine=frequency=440:sample_rate=48000" -shortest -c:v copy -c:a aac \
  "$v/audio.mp4"
# All at once; the rotation is written by a second, copying pass (an encoding pass drops it).
ff -i "$src" -f lavfi -i "sine=frequency=440:sample_rate=48000" -shortest \
  -vf "scale=3840:2160:flags=bicubic,fps=60,setpts='(N+0.4*eq(mod(N,3),1))/(60*TB)'" \
  -fps_mode passthrough -c:v libx265 -x265-params log-level=error -crf 20 -tag:v hvc1 \
  -c:a aac "$v/all-unrotated.mp4"
ff -i "$v/all-unrotated.mp4" -c copy -metadata:s:v:0 rotate=90 "$v/all.mp4"
rm -f "$v/all-unrotated.mp4"

printf '%-9s %3s %10s %11s %8s %8s %7s %6s\n' variant rc registered keyframes rotation JDI dJDI time
plain_jdi=""
read -r -a variants <<<"${VARIANTS:-plain portrait hevc 4k60 vfr audio all}"
for name in "${variants[@]}"; do
  report=$out/report-$name
  rm -rf "$report"
  t0=$(date +%s.%N)
  rc=0
  # shellcheck disable=SC2086
  "$jointdq" run "$v/$name.mp4" --out "$report" $sizes -q >"$out/$name.log" 2>&1 || rc=$?
  t1=$(date +%s.%N)
  if [ "$rc" = 0 ]; then
    read -r reg size rot jdi < <(node -e '
      const fs = require("fs");
      const r = JSON.parse(fs.readFileSync(process.argv[1] + "/report.json"));
      const c = JSON.parse(fs.readFileSync(process.argv[1] + "/reconstruction/cameras.json"));
      const k = c.intrinsics, o = c.frames[0].orientation || {};
      console.log(r.frames_registered + "/" + r.frames_used, k.width + "x" + k.height,
                  o.video_rotation_deg || 0, r.jdi_percent.toFixed(3));
    ' "$PWD/$report")
    [ -n "$plain_jdi" ] || plain_jdi=$jdi  # the first variant's (plain unless VARIANTS says)
    d=$(node -e "console.log(Math.abs($jdi - $plain_jdi).toFixed(3))")
  else
    reg="-" size="-" rot="-" jdi="-" d="-"
  fi
  printf '%-9s %3s %10s %11s %8s %8s %7s %6.0f\n' "$name" "$rc" "$reg" "$size" "$rot" "$jdi" "$d" \
    "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')"
done
echo "true JDI: $truth %"
