#!/usr/bin/env bash
# Unpacks a deployment bundle into an empty folder and runs one of its
# programs there, under an emulator with no sysroot (QEMU_LD_PREFIX unset):
# what the board gets is the archive and nothing else of the build machine's.
# usage: run_unpacked.sh ARCHIVE DIR EMULATOR PROGRAM [ARGS...]
#   PROGRAM is a path inside the bundle's top folder, e.g. bin/dqp-node
set -euo pipefail
archive="${1:?usage: run_unpacked.sh ARCHIVE DIR EMULATOR PROGRAM [ARGS...]}" dir="${2:?}" emulator="${3:?}" program="${4:?}"
shift 4
[ -f "$archive" ] || { echo "run_unpacked: no $archive (build the board's dqp-bundle)" >&2; exit 1; }
rm -rf "$dir" && mkdir -p "$dir"
tar xzf "$archive" -C "$dir"
top="$dir/$(basename "$archive" .tar.gz)"
[ -x "$top/$program" ] || { echo "run_unpacked: the bundle has no $program" >&2; exit 1; }
exec env -u QEMU_LD_PREFIX "$emulator" "$top/$program" "$@"
