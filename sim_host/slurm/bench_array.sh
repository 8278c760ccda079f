#!/usr/bin/env bash
# ./dqp bench --slurm N [--slurm-wait] BENCH OPTIONS... --json FILE
#
# Splits a bench campaign into N shards, one task of a Slurm job array each,
# and a merge job that runs once every shard has succeeded
# (--dependency=afterok). The runs are deterministic per seed, so the merged
# FILE holds the same runs as the campaign in one process.
#
# Writes, beside FILE: FILE's stem + .slurm/ with campaign.sbatch and
# merge.sbatch (the job scripts, kept for the record), shard-I.json and
# shard-I.log (one per task), merge.log. The merge writes FILE and, when given,
# the --markdown and --svg files. Every path must be on a file system the
# compute nodes share with this machine (the job runs this tree's dqp-sim).
#
# --slurm-wait: block until the merge job ends (sbatch --wait), exit with its
# status. sbatch's own input variables choose the partition, the time limit
# and the rest (SBATCH_PARTITION, SBATCH_TIMELIMIT, SBATCH_ACCOUNT...).
#
# usage: bench_array.sh DQP_SIM SHARDS WAIT(0|1) BENCH OPTIONS...
set -euo pipefail
sim="$1" shards="$2" wait="$3"
shift 3
die() { printf 'dqp: error: bench --slurm: %s\n' "$*" >&2; exit 2; }
[[ "$shards" =~ ^[0-9]+$ ]] && [ "$shards" -ge 1 ] && [ "$shards" -le 10000 ] || die "N must be a whole number from 1 to 10000, got '$shards'"
command -v sbatch >/dev/null || die "sbatch not found: run this on a Slurm login node (or install slurm-client)"

# The shards get their own --json and no pictures or tables; the merge gets
# the user's outputs. --shard and --merge are this script's to set.
json="" markdown="" svg="" jobs=""
shard_args=() prev=""
for arg in "$@"; do
  case "$prev" in
    --json|--out) json="$arg"; prev=""; continue ;;
    --markdown) markdown="$arg"; prev=""; continue ;;
    --svg) svg="$arg"; prev=""; continue ;;
    --jobs) jobs="$arg"; prev=""; continue ;;
  esac
  case "$arg" in
    --json|--out|--markdown|--svg|--jobs) prev="$arg"; continue ;;
    --json=*|--out=*) json="${arg#*=}"; continue ;;
    --markdown=*) markdown="${arg#*=}"; continue ;;
    --svg=*) svg="${arg#*=}"; continue ;;
    --jobs=*) jobs="${arg#*=}"; continue ;;
    --shard|--shard=*|--merge|--merge=*) die "$arg: the shards and the merge are set by --slurm" ;;
  esac
  shard_args+=("$arg")
done
[ -z "$prev" ] || die "$prev needs a value"
[ -n "$json" ] || die "--json FILE is needed: where the merged campaign goes"
# One worker per CPU Slurm gives a task (--jobs, default 1).
[ -n "$jobs" ] || jobs=1
[[ "$jobs" =~ ^[0-9]+$ ]] && [ "$jobs" -ge 1 ] || die "--jobs must be at least 1 with --slurm (CPUs per task)"

abspath() { local d; d="$(cd "$(dirname "$1")" 2>/dev/null && pwd)" || die "$1: its folder does not exist"; printf '%s/%s\n' "$d" "$(basename "$1")"; }
json="$(abspath "$json")"
[ -z "$markdown" ] || markdown="$(abspath "$markdown")"
[ -z "$svg" ] || svg="$(abspath "$svg")"
dir="${json%.json}.slurm"
mkdir -p "$dir"
rm -f "$dir"/shard-*.json "$dir"/shard-*.log "$dir"/merge.log

quoted="$(printf ' %q' "${shard_args[@]}")"
cat > "$dir/campaign.sbatch" <<EOF
#!/usr/bin/env bash
#SBATCH --job-name=dqp-bench
#SBATCH --array=1-$shards
#SBATCH --cpus-per-task=$jobs
#SBATCH --output=$dir/shard-%a.log
# Written by ./dqp bench --slurm: shard \$SLURM_ARRAY_TASK_ID of $shards.
exec $(printf '%q' "$sim") bench$quoted --jobs $jobs --quiet \\
  --shard "\$SLURM_ARRAY_TASK_ID/$shards" --json "$dir/shard-\$SLURM_ARRAY_TASK_ID.json"
EOF
outputs=(--json "$json")
[ -z "$markdown" ] || outputs+=(--markdown "$markdown")
[ -z "$svg" ] || outputs+=(--svg "$svg")
cat > "$dir/merge.sbatch" <<EOF
#!/usr/bin/env bash
#SBATCH --job-name=dqp-bench-merge
#SBATCH --output=$dir/merge.log
# Written by ./dqp bench --slurm: runs once every shard has succeeded.
shards=()
for i in \$(seq 1 $shards); do shards+=("$dir/shard-\$i.json"); done
exec $(printf '%q' "$sim") bench --merge "\${shards[@]}"$(printf ' %q' "${outputs[@]}")
EOF

array="$(sbatch --parsable "$dir/campaign.sbatch")" || die "sbatch refused the job array ($dir/campaign.sbatch)"
array="${array%%;*}"
wait_flag=()
[ "$wait" = 1 ] && wait_flag=(--wait)
printf 'dqp: bench --slurm: job array %s (%s shards), logs in %s/\n' "$array" "$shards" "$dir" >&2
set +e
merge="$(sbatch --parsable "${wait_flag[@]}" --dependency="afterok:$array" --kill-on-invalid-dep=yes "$dir/merge.sbatch")"
rc=$?
set -e
if [ "$wait" = 1 ]; then
  [ "$rc" -eq 0 ] || die "the campaign did not complete (sbatch exit $rc): see $dir/shard-*.log and $dir/merge.log"
  printf 'dqp: bench --slurm: merged %s shards into %s\n' "$shards" "$json" >&2
else
  [ "$rc" -eq 0 ] || die "sbatch refused the merge job ($dir/merge.sbatch)"
  printf 'dqp: bench --slurm: merge job %s writes %s once every shard succeeded\n' "${merge%%;*}" "$json" >&2
fi
