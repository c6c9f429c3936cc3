#!/usr/bin/env bash
# A batch of joints through Slurm into a PostgreSQL history, for real, on this one machine
# (docs/fleet.md). As root, it starts its own munged, slurmctld and slurmd (one node, this
# machine's CPUs) and a PostgreSQL 15 server, all in a temporary folder, and stops everything it
# started when it ends, also on failure. Then:
#   1. renders N synthetic joints (videos with markers; kept in OUT_DIR/joints for re-runs);
#   2. runs them sequentially, one `jointdq run` after another (SQLite history), timed;
#   3. submits the same joints with `jointdq run --manifest --slurm --wait` into new report
#      folders, the history in PostgreSQL, timed: N reports, N history rows with the JDIs of the
#      sequential run, and the scheduler's cost over the sequential run;
#   4. kills one task of a 3-joint array mid-run (SIGKILL, as the out-of-memory killer would):
#      it requeues itself and completes, reusing its finished stages; a wrong manifest line in
#      the same array is reported with its line number while the other lines run;
#   5. bad input: an unreachable database and a missing sbatch each give a one-line error and
#      submit nothing.
# Prints a table of the figures and exits non-zero when a check fails.
#
#   sudo bench/fleet.sh [N] [OUT_DIR]     defaults: 20 joints, out/fleet
#   FLEET_FRAMES=12 FLEET_SIZE=960x540    the rendered joints (defaults)
# Needs a Release build in build/ (or JOINTDQ_BUILD=dir) and the packages slurm-wlm, munge and
# postgresql-15 (installed with apt-get when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-20}
out=$(realpath -m "${2:-out/fleet}")
jointdq=$(realpath "${JOINTDQ_BUILD:-build}/src/app/jointdq")
frames=${FLEET_FRAMES:-12}
size=${FLEET_SIZE:-960x540}
if [ "$(id -u)" -ne 0 ]; then
  echo "bench/fleet.sh: run as root: it starts munged, slurmctld, slurmd and PostgreSQL" >&2
  exit 2
fi
pg=/usr/lib/postgresql/15/bin
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null || [ ! -x $pg/initdb ]; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=300 \
    --no-install-recommends slurm-wlm slurm-client munge postgresql-15 >/dev/null
fi

tmp=$(mktemp -d /tmp/jointdq-fleet.XXXXXX)
chmod 755 "$tmp"
failures=0
check() {  # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then echo "  ok    $what"; else echo "  FAIL  $what"; failures=$((failures + 1)); fi
}
cleanup() {
  set +e
  [ -n "${SLURM_CONF:-}" ] && scancel --quiet --user=root 2>/dev/null
  for pidfile in "$tmp"/slurmd.pid "$tmp"/slurmctld.pid "$tmp"/munge/munged.pid; do
    [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null
  done
  [ -d "$tmp/pg/data" ] && runuser -u postgres -- $pg/pg_ctl -D "$tmp/pg/data" -m fast -w stop >/dev/null 2>&1
  sleep 1
  rm -rf "$tmp"
}
trap cleanup EXIT

echo "== starting munged, slurmctld, slurmd and PostgreSQL 15 in $tmp"
# munge: its own key, socket and state, so that a munged already running is left alone.
mkdir -p "$tmp/munge"
chown munge:munge "$tmp/munge"
runuser -u munge -- /usr/sbin/mungekey --create --keyfile="$tmp/munge/munge.key" >/dev/null
runuser -u munge -- /usr/sbin/munged --key-file="$tmp/munge/munge.key" \
  --socket="$tmp/munge/munge.sock" --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munge/log" \
  --seed-file="$tmp/munge/seed"
host=$(hostname)
cpus=$(nproc)
port=$((20000 + RANDOM % 20000))
mkdir -p "$tmp/state" "$tmp/spool"
cat >"$tmp/slurm.conf" <<EOF
ClusterName=jointdqfleet
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
SlurmctldPort=$port
SlurmdPort=$((port + 1))
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MinJobAge=3600
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=fleet Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$tmp/slurm.conf
slurmctld
slurmd
for _ in $(seq 1 30); do sinfo -h -o %t 2>/dev/null | grep -q idle && break; sleep 1; done
sinfo -h -o "  slurm: partition %P, node %N, %c CPUs, %t"

mkdir -p "$tmp/pg"
chown postgres:postgres "$tmp/pg"
runuser -u postgres -- $pg/initdb -D "$tmp/pg/data" -A trust -U postgres >/dev/null
pgport=$((port + 2))
runuser -u postgres -- $pg/pg_ctl -D "$tmp/pg/data" -l "$tmp/pg/log" -w \
  -o "-c listen_addresses='' -c unix_socket_directories=$tmp/pg -p $pgport" start >/dev/null
runuser -u postgres -- $pg/createdb -h "$tmp/pg" -p $pgport jointdq
db="postgresql:///jointdq?host=$tmp/pg&port=$pgport&user=postgres"
psql_q() { runuser -u postgres -- psql -h "$tmp/pg" -p $pgport -d jointdq -At -c "$1"; }
echo "  postgres: $(psql_q 'SHOW server_version')"

echo "== rendering $n joints ($frames frames ${size}) in $out/joints"
surfaces=(sidewalk parking jpcp random)
mkdir -p "$out/joints"
seq_csv=$out/sequential.csv
slurm_csv=$out/slurm.csv
echo "input,report_dir,joint_id,marker_sizes" >"$seq_csv"
echo "input,report_dir,joint_id,marker_sizes" >"$slurm_csv"
# Seeds 8601, 8602, ...; 8611 is left out, as when docs/fleet.md's figures were measured (jointdq
# then refused it: docs/fleet.md).
seeds=()
for ((seed = 8601; ${#seeds[@]} < n; seed++)); do
  [ "$seed" -ne 8611 ] && seeds+=("$seed")
done
for seed in "${seeds[@]}"; do
  j=$out/joints/j$seed
  if [ ! -f "$j/video.mp4" ]; then
    "$jointdq" synth --out "$j" --seed "$seed" --surface "${surfaces[$(((seed - 8601) % 4))]}" \
      --frames "$frames" --width "${size%x*}" --height "${size#*x}" --markers --video -q
  fi
  sizes=$(grep -o '"id": *[0-9]*\|"size_mm": *[0-9.e+-]*' "$j/scene.json" | paste - - |
    sed -E 's/"id": *([0-9]+)\s+"size_mm": *([0-9.e+-]+)/\1:\2/' | tr '\n' ' ')
  echo "joints/j$seed/video.mp4,seq/r$seed,J$seed,${sizes% }" >>"$seq_csv"
  echo "joints/j$seed/video.mp4,slurm/r$seed,J$seed,${sizes% }" >>"$slurm_csv"
done
rm -rf "$out/seq" "$out/slurm" "$out/slurm-kill" "$out/seq.sqlite" "$out"/*.slurm

echo "== $n joints sequentially: one jointdq run after another (SQLite history)"
# What each array task runs, one after another on this machine: the scheduler's cost is the
# difference. (One `jointdq run --manifest` process is faster still from its second joint on:
# its memory and libtorch are warm; docs/fleet.md.)
mkdir -p "$out/seq"
: >"$out/sequential.jdi"
t0=$(date +%s.%N)
tail -n +2 "$seq_csv" | while IFS=, read -r input report joint sizes; do
  args=()
  for s in $sizes; do args+=(--marker-size "$s"); done
  (cd "$out" && "$jointdq" run "$input" --out "$report" --joint-id "$joint" --db seq.sqlite \
    --threads "$cpus" "${args[@]}" >"$report.txt" 2>&1) || true
  jdi=$(sed -nE 's/^  verdict .*\(JDI ([0-9.]+) %.*/\1/p' "$out/$report.txt")
  echo "$joint ${jdi:--}" >>"$out/sequential.jdi"
done
t1=$(date +%s.%N)
seq_s=$(echo "$t1 - $t0" | bc)
sort -o "$out/sequential.jdi" "$out/sequential.jdi"
seq_ok=$(grep -vc ' -$' "$out/sequential.jdi" || true)

echo "== the same $n joints through Slurm (--slurm --wait, PostgreSQL history)"
t0=$(date +%s.%N)
"$jointdq" run --manifest "$slurm_csv" --slurm --wait --db "$db" --threads "$cpus" -q \
  >"$out/slurm.txt" || true
t1=$(date +%s.%N)
slurm_s=$(echo "$t1 - $t0" | bc)
cat "$out/slurm.txt"
psql_q "SELECT joint_id || ' ' || to_char(jdi_percent, 'FM990.00') FROM inspections" |
  sort >"$out/postgres.jdi"
reports=$(find "$out/slurm" -name report.json | wc -l)
rows=$(psql_q "SELECT count(*) FROM inspections")
distinct=$(psql_q "SELECT count(DISTINCT (joint_id, report_dir)) FROM inspections")
overhead=$(echo "scale=1; 100 * ($slurm_s - $seq_s) / $seq_s" | bc)
check "every joint measured sequentially ($seq_ok of $n)" [ "$seq_ok" -eq "$n" ]
check "$n report.json written by the array" [ "$reports" -eq "$n" ]
check "$n history rows in PostgreSQL, none duplicated" [ "$rows" -eq "$n" -a "$distinct" -eq "$n" ]
check "the same JDIs as the sequential run" diff -u "$out/sequential.jdi" "$out/postgres.jdi"
check "the scheduler costs under 10 % ($overhead %)" [ "$(echo "$overhead < 10" | bc)" -eq 1 ]

echo "== one task killed mid-run, and a wrong line, in a 3-joint array"
kill_csv=$out/kill.csv
{
  echo "input,report_dir,joint_id,marker_sizes"
  sed -n 2,3p "$slurm_csv" | sed 's#,slurm/r#,slurm-kill/r#'
  echo "joints/missing-column.mp4,slurm-kill/bad"
  sed -n 4p "$slurm_csv" | sed 's#,slurm/r#,slurm-kill/r#'
} >"$kill_csv"
killed_dir=$(sed -n 3p "$kill_csv" | cut -d, -f2)
t0=$(date +%s.%N)
set +e
"$jointdq" run --manifest "$kill_csv" --slurm --wait --db "$db" --threads "$cpus" \
  >"$out/kill.txt" 2>"$out/kill.err" &
waiter=$!
# Kill the second joint's task once its segmentation is finished (during the reconstruction).
for _ in $(seq 1 600); do
  grep -q '"segment"' "$out/$killed_dir/.jointdq/stages.json" 2>/dev/null && break
  sleep 0.5
done
pkill -KILL -f -- "--manifest-task 1 " || true
wait $waiter
kill_rc=$?
set -e
t1=$(date +%s.%N)
kill_s=$(echo "$t1 - $t0" | bc)
cat "$out/kill.txt" "$out/kill.err"
kill_outcome=$(ls "$out"/kill.slurm/outcomes/*/line-3.json)
check "the killed task was requeued once and completed" \
  grep -q '"restarts": 1' "$kill_outcome"
check "it reused its finished stages" grep -q "reused" "$out/kill.slurm/logs/task-1.log"
check "its report is there" [ -f "$out/$killed_dir/report.json" ]
check "the wrong line is reported by its number" grep -q "line 4: 2 fields, the header has 4" "$out/kill.err"
check "the other lines ran (4 lines, 1 failed)" grep -q "4 joints, 1 failed" "$out/kill.txt"
check "the batch exits 1 for the wrong line" [ "$kill_rc" -eq 1 ]
kill_rows=$(psql_q "SELECT count(*) FROM inspections WHERE report_dir LIKE '%slurm-kill%'")
check "3 history rows for the 3 good lines" [ "$kill_rows" -eq 3 ]

echo "== bad input: nothing is submitted"
jobs_before=$(scontrol show jobs 2>/dev/null | grep -c JobId=)
err=$("$jointdq" run --manifest "$slurm_csv" --slurm --db "postgresql://jdq@127.0.0.1:1/x" -q 2>&1 >/dev/null) && rc=0 || rc=$?
echo "  $err"
check "an unreachable database: one line, exit 1" [ "$rc" -eq 1 -a "$(echo "$err" | wc -l)" -eq 1 ]
err=$(PATH=/nonexistent "$jointdq" run --manifest "$slurm_csv" --slurm --db "$db" -q 2>&1 >/dev/null) && rc=0 || rc=$?
echo "  $err"
check "no sbatch: one line, exit 1" [ "$rc" -eq 1 -a "$(echo "$err" | wc -l)" -eq 1 ]
check "neither submitted a job" [ "$(scontrol show jobs 2>/dev/null | grep -c JobId=)" -eq "$jobs_before" ]

echo
echo "| figure | value |"
echo "| --- | --- |"
echo "| joints | $n ($frames frames ${size}, 4 surfaces) |"
echo "| sequential, one jointdq run after another | $(printf %.1f "$seq_s") s |"
echo "| Slurm array, --slurm --wait | $(printf %.1f "$slurm_s") s |"
echo "| scheduler cost over sequential | $overhead % |"
echo "| reports / PostgreSQL rows / JDIs equal | $reports / $rows / $(diff -q "$out/sequential.jdi" "$out/postgres.jdi" >/dev/null && echo yes || echo no) |"
echo "| 3-joint array with one task killed | $(printf %.1f "$kill_s") s (Slurm holds a requeued task about 2 minutes) |"
echo "| failed checks | $failures |"
[ "$failures" -eq 0 ]
