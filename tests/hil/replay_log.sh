#!/usr/bin/env bash
# ctest: dqp-node --replay on a HIL run's bus log, with the node options that
# run used; passes when every replayed setpoint equals the recorded frame.
# usage: replay_log.sh DQP_NODE HIL_OUT_DIR
set -euo pipefail
node="$1" run="$2"
read -r -a args < "$run/node-args.txt"
set +e
"$node" --replay "$run/bus.log" "${args[@]}" --replay-out "$run/replayed.log" --report "$run/replay.json" --quiet
rc=$?
set -e
cat "$run/replay.json"
/usr/bin/python3 - "$run/replay.json" "$rc" <<'PY'
import json, sys
r, rc = json.load(open(sys.argv[1])), int(sys.argv[2])
sp = r["setpoints"]
print(f"replayed {sp['replayed']} setpoints of {sp['recorded']} recorded: {sp['identical']} identical, "
      f"{sp['different']} different, {sp['not_in_log']} not in the log; {r['plans']} plans; {r['verdict']}")
ok = rc == 0 and sp["recorded"] > 500 and sp["identical"] == sp["recorded"] == sp["replayed"]
sys.exit(0 if ok else 1)
PY
# The picture of the replayed mission, as fly draws it: the flown path and the
# replayed setpoints must be in it.
"$(dirname "$node")/../../sim_host/dqp-sim" draw-log --log "$run/bus.log" --replayed "$run/replayed.log" --world indoor \
  --svg "$run/replay.svg"
grep -q 'stroke="#1040ff"' "$run/replay.svg" && grep -q 'stroke-dasharray="3,2"' "$run/replay.svg" \
  || { echo "replay.svg lacks the flown path or the setpoints" >&2; exit 1; }
