#!/usr/bin/env bash
# Kills `jointdq run` with SIGKILL at random moments and checks what a user would then see
# (docs/reliability.md, "Faults"). One small synthetic joint is inspected once to completion
# (the reference and its duration T); then, KILLS times (20), a fresh report folder is started,
# the run is killed at a random moment in (0, T), and:
#   - the folder never holds a stale or partial report: report.json is absent, or complete and
#     identical to the reference (times and timings aside);
#   - a re-run into the same folder completes and gives the reference report.json;
#   - the history holds exactly one inspection of the joint for that folder.
# Prints one line per kill and a summary; exits non-zero on any failure.
#
#   bash bench/kill_run.sh            # 20 kills
#   KILLS=5 SEED=7 bash bench/kill_run.sh
# Environment: KILLS (20), SEED (11, of the rendered joint and of the kill moments), FRAMES
# (16), JOINTDQ (build/src/app/jointdq), OUT (out/kill-run).
set -euo pipefail
cd "$(dirname "$0")/.."
jointdq=${JOINTDQ:-build/src/app/jointdq}
kills=${KILLS:-20}
seed=${SEED:-11}
out=${OUT:-out/kill-run}
mkdir -p "$out"
rm -rf "$out/reference" "$out/killed" "$out/history.sqlite"
# The joint, with AprilTag markers of known size in view (kept between runs of this script).
[ -f "$out/joint/scene.json" ] ||
  "$jointdq" synth --seed "$seed" --frames "${FRAMES:-16}" --width 960 --height 540 --markers \
    --video --out "$out/joint" -q >/dev/null
read -r -a markers <<<"$(python3 -c '
import json, sys
print(" ".join("--marker-size %d:%.6f" % (m["id"], m["size_mm"])
               for m in json.load(open(sys.argv[1]))["markers"]))' "$out/joint/scene.json")"
run() {  # run REPORT_DIR: one inspection of the joint into REPORT_DIR
  "$jointdq" run "$out/joint/video.mp4" --out "$1" "${markers[@]}" --joint-id K1 \
    --db "$out/history.sqlite" --date 2026-06-01 -q
}
run_exec() { # the same, replacing the calling (sub)shell
  exec "$jointdq" run "$out/joint/video.mp4" --out "$1" "${markers[@]}" --joint-id K1 \
    --db "$out/history.sqlite" --date 2026-06-01 -q
}
# report.json without what differs from run to run: times, timings, which stages were reused.
normalised() {
  python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
for k in ("created", "run_wall_s", "timings_s", "reconstruct_steps_s", "stages_reused",
          "segment_seconds_per_frame"):
    r.pop(k, None)
print(json.dumps(r, sort_keys=True))' "$1"
}

start=$(date +%s.%N)
run "$out/reference" >/dev/null
full=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
normalised "$out/reference/report.json" >"$out/reference.txt"
echo "reference run: $(printf '%.1f' "$full") s"

failures=0
RANDOM=$seed
for ((k = 1; k <= kills; ++k)); do
  dir=$out/killed
  rm -rf "$dir"
  at=$(awk -v t="$full" -v r="$RANDOM" 'BEGIN { printf "%.2f", t * (0.02 + 0.96 * r / 32767) }')
  (exec >/dev/null 2>&1; run_exec "$dir") &  # $! is then jointdq itself, not a subshell
  pid=$!
  sleep "$at"
  kill -9 "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  seen="no report"
  problem=""
  if [ -f "$dir/report.json" ]; then
    seen="a report"
    if ! normalised "$dir/report.json" >"$out/seen.txt" 2>/dev/null; then
      problem="partial report.json"
    elif ! cmp -s "$out/seen.txt" "$out/reference.txt"; then
      problem="stale report.json"
    fi
  fi
  if [ -z "$problem" ] && ! run "$dir" >"$out/rerun.log" 2>&1; then
    problem="re-run failed: $(tail -n 1 "$out/rerun.log")"
  fi
  if [ -z "$problem" ]; then
    normalised "$dir/report.json" >"$out/seen.txt"
    cmp -s "$out/seen.txt" "$out/reference.txt" || problem="re-run report differs"
  fi
  rows=$(python3 -c '
import sqlite3, sys
c = sqlite3.connect(sys.argv[1])
print(c.execute("select count(*) from inspections where joint_id = ? and report_dir like ?",
                ("K1", "%/killed")).fetchone()[0])' "$out/history.sqlite")
  [ -z "$problem" ] && [ "$rows" != 1 ] && problem="history holds $rows inspections of the folder"
  printf 'kill %2d at %6.2f s (%s): %s\n' "$k" "$at" "$seen" "${problem:-ok}"
  [ -z "$problem" ] || failures=$((failures + 1))
done
echo "$((kills - failures)) of $kills kills survived (re-run complete, the reference report, one history row)"
((failures == 0))
