#!/usr/bin/env bash
# ctest: dqp-replay on a HIL run's bus log, with the node options that
# run used; passes when every replayed setpoint equals the recorded frame, or,
# when a plan was cut by its deadline in flight (the emulated CPU is slow, and
# a loaded host makes it slower), when every setpoint before the first cut
# plan took effect is identical and the report names the cut.
# usage: replay_log.sh DQP_REPLAY HIL_OUT_DIR
set -euo pipefail
replay="$1" run="$2"
read -r -a args < "$run/node-args.txt"
# The run's key, as the flight used it (a shared folder may have widened its mode).
chmod 600 "$run/bus.key"
set +e
"$replay" --replay "$run/bus.log" "${args[@]}" --key "$run/bus.key" --replay-out "$run/replayed.log" --report "$run/replay.json" --quiet
rc=$?
set -e
cat "$run/replay.json"
/usr/bin/python3 - "$run/replay.json" "$rc" <<'PY'
import json, sys
r, rc = json.load(open(sys.argv[1])), int(sys.argv[2])
sp = r["setpoints"]
print(f"replayed {sp['replayed']} setpoints of {sp['recorded']} recorded: {sp['identical']} identical, "
      f"{sp['different']} different, {sp['not_in_log']} not in the log; {r['plans']} plans; {r['verdict']}")
exact = rc == 0 and sp["identical"] == sp["recorded"] == sp["replayed"]
explained = rc == 1 and r["explained_by_deadline_cuts"] and sp["not_in_log"] == 0 and sp["identical"] > 0
if explained:
    print(f"not exact, explained: first difference at {r['first_difference_s']} s, after the deadline cut(s) {r['deadline_cuts']}")
sys.exit(0 if sp["recorded"] > 500 and (exact or explained) else 1)
PY
# The picture of the replayed mission, as fly draws it: the flown path and the
# replayed setpoints must be in it.
"$(dirname "$replay")/dqp-sim" draw-log --log "$run/bus.log" --replayed "$run/replayed.log" --world indoor \
  --svg "$run/replay.svg"
grep -q 'stroke="#1040ff"' "$run/replay.svg" && grep -q 'stroke-dasharray="3,2"' "$run/replay.svg" \
  || { echo "replay.svg lacks the flown path or the setpoints" >&2; exit 1; }
