#!/usr/bin/env bash
# ctest deploy.the_documented_steps_work: every shell block of docs/deploy.md,
# as written. The build machine's blocks run in the source tree; the board's
# on an emulated Jetson: the Cortex-A57 VM booting Debian's arm64 systemd as
# PID 1 (toolchains/vm/board-root.sh, run-in-vm.sh with DQP_VM_SYSTEM_ROOT),
# its CAN interface can0 (virtual). Then what the steps promise is checked:
# the node active as user dqp with exactly CAP_IPC_LOCK and CAP_SYS_NICE, its
# loop at SCHED_FIFO 20, heartbeats on can0, a restart after a kill, the key
# mode 600, a second install that keeps the settings.
#
# usage: run_deploy_doc.sh SOURCE_DIR OUT_DIR
set -euo pipefail
src="$(cd "$1" && pwd -P)"
rm -rf "$2" && mkdir -p "$2"
out="$(cd "$2" && pwd -P)"
die() { printf 'deploy test: %s\n' "$*" >&2; exit 1; }

python3 "$src/tests/deploy/doc_steps.py" "$src/docs/deploy.md" "$out/steps"

# The build machine's steps make out/deploy/bus.key, which keygen will not
# overwrite: a key of the user's already there is set aside and put back.
kept=""
if [ -e "$src/out/deploy/bus.key" ]; then
  kept="$src/out/deploy/bus.key.kept-by-deploy-test.$$"
  mv "$src/out/deploy/bus.key" "$kept"
fi
restore() { [ -z "$kept" ] || mv -f "$kept" "$src/out/deploy/bus.key"; }
trap restore EXIT
mkdir -p "$out/board-home"
for step in "$out"/steps/host-*.sh; do
  printf '== build machine: %s\n' "$(basename "$step")"
  (cd "$src" && bash "$step") || die "the documented step $(basename "$step") failed on the build machine"
done
# "Copy it to the board".
mv "$src/out/deploy/bus.key" "$out/board-home/bus.key"
cp "$src/out/deploy/dqp-jetson-nano.tar.gz" "$out/board-home/"
restore; trap - EXIT

cat > "$out/vm-run.sh" <<'BOARD'
#!/bin/bash
# The board, booted by systemd: its CAN interface (virtual here).
set -uo pipefail
fail() { echo "deploy test: $*"; journalctl -u dqp-node -u dqp-can --no-pager | tail -25; exit 1; }
ip link add dev can0 type vcan || fail "cannot create can0"
run="$PWD"
for step in $(ls steps/board-*.sh | sort -t- -k2 -n); do
  echo "== board: $(basename "$step")"
  (cd "$run/board-home" && bash "$run/$step") || fail "the documented step $(basename "$step") failed on the board"
done
echo "== board: what the steps promise"
systemd-analyze verify /etc/systemd/system/dqp-node.service /etc/systemd/system/dqp-can.service || fail "systemd-analyze verify finds fault with the units"
[ "$(systemctl is-active dqp-node)" = active ] || fail "dqp-node is not active"
pid="$(systemctl show -p MainPID --value dqp-node)"
[ "$(ps -o user= -p "$pid")" = dqp ] || fail "dqp-node runs as $(ps -o user= -p "$pid"), not dqp"
caps="$(sed -n 's/^CapEff:\t*//p' "/proc/$pid/status")"
# CAP_IPC_LOCK is bit 14, CAP_SYS_NICE bit 23: 0x804000, and nothing else.
[ "$caps" = 0000000000804000 ] || fail "dqp-node's effective capabilities are $caps ($(getpcaps "$pid" 2>&1)), not CAP_IPC_LOCK and CAP_SYS_NICE alone"
policy="$(chrt -p "$pid")"
echo "$policy"
case "$policy" in *"policy: SCHED_FIFO"*"priority: 20"*) ;; *) fail "the node loop is not at SCHED_FIFO 20" ;; esac
[ "$(stat -c '%a %U' /etc/dqp/bus.key)" = "600 dqp" ] || fail "/etc/dqp/bus.key is $(stat -c '%a %U' /etc/dqp/bus.key), not 600 dqp"
beats="$(timeout 10 candump -n 10 can0,110:7FF | wc -l)"
[ "$beats" = 10 ] || fail "$beats heartbeats on can0 in 10 s, not 10"
kill -KILL "$pid"
for _ in $(seq 100); do
  sleep 0.1
  again="$(systemctl show -p MainPID --value dqp-node)"
  [ "$again" != 0 ] && [ "$again" != "$pid" ] && [ "$(systemctl is-active dqp-node)" = active ] && break
done
[ "$again" != 0 ] && [ "$again" != "$pid" ] || fail "systemd did not restart dqp-node within 10 s of a kill"
echo "restarted: pid $pid killed, pid $again running"
(cd board-home/dqp-jetson-nano && ./install.sh --key ../bus.key) || fail "the second install failed"
grep -q -- '--area -20,-20,60,40' /etc/dqp/node.env || fail "the second install lost the edited /etc/dqp/node.env"
[ -f /etc/dqp/node.env.new ] || fail "the second install left no node.env.new beside the kept one"
/opt/dqp/sbin/dqp-can-up can0 fast 2>&1; [ $? = 2 ] || fail "dqp-can-up took a bit rate that is not a number"
echo "deploy test: every documented step ran, and did what it says"
BOARD
chmod +x "$out/vm-run.sh"
vm="$src/build/jetson-nano/vm/aarch64" board_root="$src/build/board-arm64"
bash "$src/toolchains/vm/make-vm.sh" aarch64 "$vm"
bash "$src/toolchains/vm/board-root.sh" "$board_root"
set +e
DQP_VM_SYSTEM_ROOT="$(cd "$board_root/root" && pwd -P)" DQP_VM_CPUS=2 bash "$src/toolchains/vm/run-in-vm.sh" aarch64 "$vm" "$out" 900
rc=$?
set -e
cat "$out/vm-run.log" 2>/dev/null
exit "$rc"
