#!/usr/bin/env bash
# The joint history under concurrent writers (docs/history.md, "Many writers"): 20 writer
# processes record 100 inspections each, plus 5 re-records each of an earlier report folder,
# all at once, into (a) an SQLite file and (b) a throwaway PostgreSQL 15 server (or the empty
# database of --postgres URI); then the rows are checked (exactly 20 x 100, one per joint and
# report folder, each with its last value) and the database's own consistency check runs
# (PRAGMA integrity_check; pg_amcheck --heapallindexed). Prints wall time and inspections/s.
#
#   bench/history_writers.sh [history_writers options]   e.g. --writers 40 --per-writer 50
#   JOINTDQ_BUILD=build-pg bench/history_writers.sh        another build folder (default build)
# Needs postgresql-15 for the throwaway server (apt-get install postgresql-15); as root the
# server runs as the postgres OS user.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${JOINTDQ_BUILD:-build}
cmake --build "$build" --target history_writers >/dev/null
exec "$build/bench/history_writers" "$@"
