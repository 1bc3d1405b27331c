#!/usr/bin/env bash
# Runs one libFuzzer target for a bounded time on a working copy of its seed corpus and fails on any
# finding; the inputs that crashed are kept in WORK/artifacts, the log in WORK/fuzz.log.
# Usage: run_fuzzer.sh FUZZER SEED_DIR WORK_DIR SECONDS
set -uo pipefail
fuzzer=$1 seeds=$2 work=$3 seconds=$4
rm -rf "$work/corpus"
mkdir -p "$work/corpus" "$work/artifacts"
cd "$work"
"$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$work/artifacts/" "$work/corpus" "$seeds" > "$work/fuzz.log" 2>&1
status=$?
grep -E "INFO: seed corpus|DONE|stat::number_of_executed_units|stat::peak_rss_mb|ERROR|SUMMARY|Test unit written" "$work/fuzz.log" | tail -n 12
echo "corpus: $(ls "$work/corpus" | wc -l) inputs; exit $status"
if [ $status -ne 0 ]; then tail -n 60 "$work/fuzz.log"; fi
exit $status
