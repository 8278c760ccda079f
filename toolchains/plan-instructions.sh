#!/usr/bin/env bash
# Instructions of each plan of a recorded flight: the flight's bus log replayed
# through dqp-replay under callgrind, counting only inside
# run_plan_job (one dump per plan). Deterministic: the same plans as in flight
# (the replay reproduces them), counted in this machine's instruction set.
#
# usage: plan-instructions.sh DQP_REPLAY LOG NODE_OPTIONS...
# Prints one JSON line: {"plans": N, "mean": I, "max": I, "each": [...]}.
set -euo pipefail
replay="$(realpath "${1:?usage: plan-instructions.sh DQP_REPLAY LOG NODE_OPTIONS...}")"
log="$(realpath "${2:?}")"
shift 2
command -v valgrind >/dev/null || { echo "plan-instructions: valgrind not found (./dqp setup tests installs it)" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
(cd "$work" && valgrind --tool=callgrind --collect-atstart=no --toggle-collect='dqp::run_plan_job(dqp::PlanJob&)' \
  --dump-after='dqp::run_plan_job(dqp::PlanJob&)' "$replay" --replay "$log" "$@" --quiet > replay.out 2> valgrind.err) || {
  rc=$?
  [ "$rc" -le 1 ] || { tail -5 "$work/valgrind.err" >&2; exit "$rc"; }
}
counts=()
pid="$(ls "$work" | sed -n 's/^callgrind\.out\.\([0-9]*\)$/\1/p' | head -1)"
for ((k = 1; ; ++k)); do  # one dump per plan, in the order they ran
  f="$work/callgrind.out.$pid.$k"
  [ -f "$f" ] || break
  counts+=("$(sed -n 's/^summary: \([0-9]*\).*/\1/p' "$f" | head -1)")
done
[ "${#counts[@]}" -gt 0 ] || { echo "plan-instructions: no plan in this log" >&2; exit 1; }
printf '%s\n' "${counts[@]}" | awk '{n++; s+=$1; if ($1>m) m=$1; each = each (n>1?", ":"") $1}
  END {printf "{\"plans\": %d, \"mean\": %.0f, \"max\": %d, \"each\": [%s]}\n", n, s/n, m, each}'
