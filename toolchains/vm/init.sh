#!/bin/busybox sh
# /init of the host-in-the-loop VM (built by make-vm.sh). Loads the CAN and
# virtio-9p modules, mounts the host's root read-only at /host and the run
# folder read-write at the same path inside it (scratch space: a tmpfs on
# /run, TMPDIR=/run), then runs the run folder's
# vm-run.sh in a chroot of the host root, with vcan0 (CAN FD, mtu 72) up.
# Its exit code goes to vm-exit in the run folder; then the VM powers off.
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev 2>/dev/null
for m in virtio_pci virtio_mmio 9pnet_virtio 9p can-raw vcan can-isotp; do modprobe "$m" 2>/dev/null; done
run_dir="$(sed -n 's/.*dqp\.run=\([^ ]*\).*/\1/p' /proc/cmdline)"
fail() { echo "dqp-vm: $*"; poweroff -f; }
mount -t 9p -o trans=virtio,version=9p2000.L,ro,msize=512000,cache=loose hostroot /host || fail "cannot mount the host root"
if [ -f /etc/dqp-own-userland ]; then
  # A foreign-architecture VM: its own userland stays the root; the host's
  # folders appear at their own paths beside it (read-only), /tmp included
  # (a checkout may live there), so the run folder's paths work unchanged.
  for d in /host/*; do
    name="${d#/host}"
    case "$name" in /proc|/sys|/dev|/run|/bin|/lib|/usr|/etc|/sbin|/lib64) continue ;; esac
    [ -d "$d" ] || continue
    mkdir -p "$name"
    mount --bind "$d" "$name"
  done
  mkdir -p /run
  mount -t tmpfs run /run || fail "cannot mount a tmpfs on /run"
  mkdir -p "$run_dir"
  mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000 rundir "$run_dir" || fail "cannot mount the run folder"
  ip link add dev vcan0 type vcan 2>/dev/null
  (cd "$run_dir" && TMPDIR=/run PATH=/usr/bin:/bin exec /bin/bash ./vm-run.sh) > "$run_dir/vm-run.log" 2>&1
  echo $? > "$run_dir/vm-exit"
  sync
  poweroff -f
fi
mount -t proc proc /host/proc
mount -t sysfs sys /host/sys
mount -t devtmpfs dev /host/dev
# Scratch space on /run, not over /tmp: the host's /tmp must stay visible,
# since the checkout (and so the binaries) may live there.
mount -t tmpfs run /host/run || fail "cannot mount a tmpfs on /run"
mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000 rundir "/host$run_dir" || fail "cannot mount the run folder"
chroot /host /bin/sh -c "export TMPDIR=/run; cd '$run_dir' && exec /bin/bash ./vm-run.sh" > "/host$run_dir/vm-run.log" 2>&1
echo $? > "/host$run_dir/vm-exit"
sync
poweroff -f
