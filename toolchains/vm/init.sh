#!/bin/busybox sh
# /init of the host-in-the-loop VM (built by make-vm.sh). Loads the CAN and
# virtio-9p modules, mounts the host's root read-only at /host and the run
# folder read-write at the same path inside it (scratch space: a tmpfs on
# /run, TMPDIR=/run), then runs the run folder's
# vm-run.sh in a chroot of the host root, with vcan0 (CAN FD, mtu 72) up.
# Its exit code goes to vm-exit in the run folder; then the VM powers off.
# With dqp.systemd=PATH the script runs instead as the default unit of the
# systemd of that folder, booted as PID 1 (below).
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev 2>/dev/null
# Pseudo-terminals: the simulator plays a serial LIDAR on one.
mkdir -p /dev/pts && mount -t devpts -o ptmxmode=0666 devpts /dev/pts 2>/dev/null
# kvaser_pci: the emulated SJA1000 controller, when the VM has one (can0).
for m in virtio_pci virtio_mmio 9pnet_virtio 9p can-raw vcan can-isotp kvaser_pci overlay; do modprobe "$m" 2>/dev/null; done
run_dir="$(sed -n 's/.*dqp\.run=\([^ ]*\).*/\1/p' /proc/cmdline)"
fail() { echo "dqp-vm: $*"; poweroff -f; }
mount -t 9p -o trans=virtio,version=9p2000.L,ro,msize=512000,cache=loose hostroot /host || fail "cannot mount the host root"
system_root="$(sed -n 's/.*dqp\.systemd=\([^ ]*\).*/\1/p' /proc/cmdline)"
if [ -n "$system_root" ]; then
  # Boot the systemd of a root folder of the host's (dqp.systemd=PATH: / for
  # the host's own, or an emulated board's, board-root.sh) as PID 1 on a
  # writable copy of it (an overlay: the folder below, a tmpfs above), the
  # default unit being the run folder's script (dqp-vm-run.service): what a
  # board's boot does, for the deployment steps that need systemd.
  # The modules systemd looks for: the host root has none of this kernel's.
  for m in autofs4 binfmt_misc; do modprobe "$m" 2>/dev/null; done
  mkdir -p /upper /newroot
  mount -t tmpfs upper /upper || fail "cannot mount the overlay's tmpfs"
  mkdir -p /upper/data /upper/work
  mount -t overlay overlay -o lowerdir="/host${system_root%/}",upperdir=/upper/data,workdir=/upper/work /newroot || fail "cannot mount the overlay root"
  mkdir -p "/newroot$run_dir"
  mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000 rundir "/newroot$run_dir" || fail "cannot mount the run folder"
  cat > /newroot/etc/systemd/system/dqp-vm-run.service <<UNIT
[Unit]
Description=the run folder's vm-run.sh
AllowIsolate=yes
SuccessAction=poweroff-force
FailureAction=poweroff-force
[Service]
Type=oneshot
Environment=TMPDIR=/run
WorkingDirectory=$run_dir
ExecStart=/bin/bash -c './vm-run.sh > vm-run.log 2>&1; echo \$\$? > vm-exit; sync'
UNIT
  rm -f /newroot/etc/machine-id; : > /newroot/etc/machine-id
  # A host that is itself a container has /.dockerenv: systemd would take the
  # VM for a container and ignore the kernel command line (systemd.unit=).
  rm -f /newroot/.dockerenv /newroot/run/.containerenv
  exec switch_root /newroot /lib/systemd/systemd
fi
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
mkdir -p /host/dev/pts 2>/dev/null; mount -t devpts -o ptmxmode=0666 devpts /host/dev/pts
# Scratch space on /run, not over /tmp: the host's /tmp must stay visible,
# since the checkout (and so the binaries) may live there.
mount -t tmpfs run /host/run || fail "cannot mount a tmpfs on /run"
mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000 rundir "/host$run_dir" || fail "cannot mount the run folder"
chroot /host /bin/sh -c "export TMPDIR=/run; cd '$run_dir' && exec /bin/bash ./vm-run.sh" > "/host$run_dir/vm-run.log" 2>&1
echo $? > "/host$run_dir/vm-exit"
sync
poweroff -f
