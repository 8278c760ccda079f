#!/usr/bin/env bash
# ctest (label cluster): a single-node Slurm on this machine (munged,
# slurmctld, slurmd from Debian's slurm-wlm and munge, with their own
# configuration, key and state in OUT_DIR, stopped afterwards), the README's
# campaign submitted as written (./dqp bench --slurm), and its merged runs
# compared with the same campaign in one process: every run equal but for
# its times.
# usage: slurm_campaign.sh SOURCE_DIR BUILD_DIR OUT_DIR
set -euo pipefail
src="$1" build="$2" out="$3"
die() { printf 'cluster: error: %s\n' "$*" >&2; exit 1; }
for tool in munged slurmctld slurmd sbatch scontrol sinfo; do
  command -v "$tool" >/dev/null || die "$tool not found (./dqp setup cluster installs slurm-wlm and munge)"
done
rm -rf "$out"
mkdir -p "$out/state" "$out/spool"
host="$(hostname -s)"
# Ports away from a real Slurm's 6817/6818, in case this machine runs one.
ctld_port=16817 slurmd_port=16818
for port in "$ctld_port" "$slurmd_port"; do
  ! (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null || die "port $port is in use: another Slurm test running?"
done

cat > "$out/slurm.conf" <<EOF
ClusterName=dqp-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$out/munge.socket
StateSaveLocation=$out/state
SlurmdSpoolDir=$out/spool
SlurmctldPidFile=$out/slurmctld.pid
SlurmdPidFile=$out/slurmd.pid
SlurmctldLogFile=$out/slurmctld.log
SlurmdLogFile=$out/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$out/slurm.conf"

# Stops the daemons and waits (10 s at most) until they are gone, so the
# next run finds its ports free.
stop() {
  local pids=() pid_file
  for pid_file in slurmd.pid slurmctld.pid munged.pid; do
    [ -f "$out/$pid_file" ] && pids+=("$(cat "$out/$pid_file")")
  done
  scontrol shutdown >/dev/null 2>&1 || true
  kill "${pids[@]}" 2>/dev/null || true
  for _ in $(seq 100); do
    kill -0 "${pids[@]}" 2>/dev/null || return 0
    sleep 0.1
  done
  kill -KILL "${pids[@]}" 2>/dev/null || true
}
trap stop EXIT
dd if=/dev/urandom of="$out/munge.key" bs=1024 count=1 status=none
chmod 600 "$out/munge.key"
munged --force --key-file="$out/munge.key" --socket="$out/munge.socket" --pid-file="$out/munged.pid" \
  --log-file="$out/munged.log" --seed-file="$out/munge.seed" || die "munged did not start ($out/munged.log)"
slurmctld || die "slurmctld did not start ($out/slurmctld.log)"
slurmd || die "slurmd did not start ($out/slurmd.log)"
for _ in $(seq 60); do
  sinfo -h -o %t 2>/dev/null | grep -q idle && break
  sleep 0.5
done
sinfo -h -o %t | grep -q idle || die "the node did not come up: $(sinfo 2>&1 | tail -1) ($out/slurmd.log)"
echo "cluster: single-node Slurm up: $(sinfo -h -o '%P %D node(s) %c CPUs %t')"

# The README's campaign, smaller: 4 shards, 6 seeds, two planners.
campaign=(--mode fly --world indoor --planners astar,dynamic-q --reps 6)
"$src/dqp" bench --slurm 4 --slurm-wait "${campaign[@]}" --json "$out/campaign.json" --markdown "$out/campaign.md"
"$build/sim_host/dqp-sim" bench "${campaign[@]}" --quiet --json "$out/one-process.json" > "$out/one-process.txt"
ls "$out"/campaign.slurm/shard-*.json | wc -l | grep -qx 4 || die "expected 4 shard results in $out/campaign.slurm/"

/usr/bin/python3 - "$out/campaign.json" "$out/one-process.json" <<'PY'
import json, sys
# What a run's timing changes (in its report and in its typed result);
# everything else is the planner's and must match.
TIMES = {"plan_cpu_ms", "wall_time_s", "peak_rss_kb", "node", "cpu_ms_per_plan"}
def timing(key):
    return key in TIMES or key.startswith("plan_ms")
def decisions(value):
    if isinstance(value, dict):
        return {k: decisions(v) for k, v in value.items() if not timing(k)}
    if isinstance(value, list):
        return [decisions(v) for v in value]
    return value
merged, single = (json.load(open(p)) for p in sys.argv[1:3])
def runs(d):
    return {(p["planner"], r["seed"]): decisions({k: v for k, v in r.items() if k != "plans"})
            | {"plan_count": len(r["plans"])} for p in d["planners"] for r in p["runs"]}
a, b = runs(merged), runs(single)
bad = [key for key in sorted(set(a) | set(b)) if a.get(key) != b.get(key)]
for key in bad[:5]:
    print(f"differs: {key}: merged {a.get(key)} vs one process {b.get(key)}")
print(f"cluster: {len(a)} merged runs vs {len(b)} in one process: {len(bad)} differ")
for p, q in zip(merged["planners"], single["planners"]):
    print(f"cluster: {p['planner']}: success {p['successes']}/{p['seeds']}, length mean "
          f"{p['length_m']['mean']:.3f} m (one process {q['length_m']['mean']:.3f} m)")
sys.exit(0 if a and not bad and len(a) == len(b) == 12 else 1)
PY
