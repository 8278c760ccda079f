#!/usr/bin/env bash
# ctest: runs a test binary where vcan exists (this host if its kernel has
# CAN, else the host-in-the-loop VM) and exits with its exit code.
# usage: run_in_vm.sh SOURCE_DIR BUILD_DIR OUT_DIR BINARY [ARGS...]
set -euo pipefail
src="$1" build="$2" out="$3"
shift 3
mkdir -p "$out"
if /usr/bin/python3 -c 'import socket; socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)' 2>/dev/null \
   && [ "${DQP_HIL_VM:-0}" != 1 ]; then
  exec "$@"
fi
bash "$src/toolchains/vm/make-vm.sh" x86_64 "$build/vm/x86_64"
{ printf '#!/bin/bash\nexec'; printf ' %q' "$@"; printf '\n'; } > "$out/vm-run.sh"
set +e
bash "$src/toolchains/vm/run-in-vm.sh" x86_64 "$build/vm/x86_64" "$out" 240
rc=$?
set -e
cat "$out/vm-run.log" 2>/dev/null || true
exit "$rc"
