#!/usr/bin/env bash
# One fuzz target for a bounded time: first every regression input (each must
# pass), then libFuzzer from the seed corpus, working in a copy so the
# checkout stays as it is. Prints the executions and the time taken.
# usage: run_fuzz.sh FUZZER SOURCE_DIR TARGET WORK_DIR SECONDS
set -euo pipefail
fuzzer="$1" src="$2" target="$3" work="$4/$target" seconds="$5"
mkdir -p "$work/corpus" "$work/../findings/$target"
regressions="$src/regressions/$target"
if [ -d "$regressions" ] && [ -n "$(ls -A "$regressions")" ]; then
  "$fuzzer" "$regressions"/* > "$work/regressions.log" 2>&1 || { cat "$work/regressions.log"; exit 1; }
  printf 'fuzz %s: %d regression inputs pass\n' "$target" "$(ls "$regressions" | wc -l)"
fi
set +e
"$fuzzer" -max_total_time="$seconds" -print_final_stats=1 -artifact_prefix="$work/../findings/$target/" \
  "$work/corpus" "$src/corpus/$target" > "$work/fuzz.log" 2>&1
rc=$?
set -e
grep -E "stat::number_of_executed_units|stat::peak_rss_mb|^#[0-9]+.*DONE" "$work/fuzz.log" || true
if [ "$rc" -ne 0 ]; then
  tail -40 "$work/fuzz.log"
  printf 'fuzz %s: FAILED; the input is in %s (add it to %s)\n' "$target" "$work/../findings/$target" "$regressions" >&2
fi
exit "$rc"
