#!/usr/bin/env bash
# A catchbench study on a Slurm cluster: one array task per shard, then a merge job
# that depends on all of them. Submit from the repository root:
#
#   deploy/slurm-study.sh SCENE THROWS SHARDS OUTDIR [extra study flags...]
#   e.g. deploy/slurm-study.sh scenes/paper-device-a.toml 100000 64 /scratch/$USER/study-a \
#            --estimators paper,lsq --set 'name=study a, 2nd run'
#
# Environment (defaults in brackets): CPUS_PER_TASK [4], MEM_PER_TASK [4G],
# TIME_LIMIT [04:00:00], MAX_RUNNING [no limit: the array's %N throttle],
# MERGE_MEM [2G], PARTITION [the cluster's default], CATCHBENCH_BIN
# [target/release/catchbench], SBATCH [sbatch], SCONTROL [scontrol].
#
# Each task runs `catchbench study ... --shard K/N --resume`, so a preempted or requeued
# task continues where it stopped; the merge job checks that every shard is there
# exactly once and writes results byte-identical to a single run, plus the report.
# The jobs run the scripts written to OUTDIR/jobs, where every argument is quoted, so
# --set values may hold spaces. More shards
# than the cluster's MaxArraySize are submitted as several arrays. On a node without a
# GPU, Mesa renders on the CPU (lavapipe or llvmpipe); LP_NUM_THREADS is set to the
# task's CPUs, so that it does not start one thread per core of a shared node.
# Build the binary first: cargo build --release -p catchbench.
set -euo pipefail
if [ $# -lt 4 ]; then
    sed -n '2,21p' "$0" >&2
    exit 2
fi
scene=$1 throws=$2 shards=$3 out=$4
shift 4
case $shards in '' | *[!0-9]* | 0) echo "SHARDS must be a positive integer (got '$shards')" >&2; exit 2 ;; esac
case $throws in '' | *[!0-9]* | 0) echo "THROWS must be a positive integer (got '$throws')" >&2; exit 2 ;; esac
bin=${CATCHBENCH_BIN:-$(pwd)/target/release/catchbench}
sbatch=${SBATCH:-sbatch}
scontrol=${SCONTROL:-scontrol}
[ -x "$bin" ] || { echo "build first: cargo build --release -p catchbench (or set CATCHBENCH_BIN)" >&2; exit 1; }
case $scene in /*) ;; *) scene=$(pwd)/$scene ;; esac
case $out in /*) ;; *) out=$(pwd)/$out ;; esac
cpus=${CPUS_PER_TASK:-4}
mkdir -p "$out/logs"

# The largest array the cluster takes: indices run 0 .. MaxArraySize-1.
max_array=$("$scontrol" show config 2>/dev/null | awk -F= '/^MaxArraySize/ {gsub(/ /, "", $2); print $2}')
case $max_array in '' | *[!0-9]* | 0) max_array=1001 ;; esac

common=(--cpus-per-task="$cpus" --mem="${MEM_PER_TASK:-4G}" --time="${TIME_LIMIT:-04:00:00}")
[ -n "${PARTITION:-}" ] && common+=(--partition="$PARTITION")
throttle=${MAX_RUNNING:+%$MAX_RUNNING}

# The jobs' scripts, every argument quoted (printf %q) for the bash that runs them.
jobdir=$out/jobs
mkdir -p "$jobdir"
{
    echo '#!/usr/bin/env bash'
    echo 'set -euo pipefail'
    echo "export LP_NUM_THREADS=\${SLURM_CPUS_PER_TASK:-$cpus}"
    echo 'k=$((SHARD_OFFSET + SLURM_ARRAY_TASK_ID))'
    printf 'exec %q study %q --throws %q --shard "$k/%q" --threads "$LP_NUM_THREADS" --resume --out %q/shard-"$k"' \
        "$bin" "$scene" "$throws" "$shards" "$out"
    if [ $# -gt 0 ]; then printf ' %q' "$@"; fi
    echo
} >"$jobdir/shard.sh"
{
    echo '#!/usr/bin/env bash'
    echo 'set -euo pipefail'
    printf 'exec %q merge' "$bin"
    for ((k = 0; k < shards; k++)); do printf ' %q' "$out/shard-$k"; done
    printf ' --out %q\n' "$out/merged"
} >"$jobdir/merge.sh"

jobs=()
for ((offset = 0; offset < shards; offset += max_array)); do
    count=$((shards - offset < max_array ? shards - offset : max_array))
    echo "submitting shards $offset..$((offset + count - 1)) as --array=0-$((count - 1))$throttle" >&2
    id=$("$sbatch" --parsable --export=ALL,SHARD_OFFSET="$offset" \
        --job-name=catchbench-shard "${common[@]}" --array="0-$((count - 1))$throttle" --requeue \
        --output="$out/logs/shards-$offset-%a.log" "$jobdir/shard.sh")
    jobs+=("${id%%;*}")
done
deps=$(IFS=:; echo "${jobs[*]}")
merge=$("$sbatch" --parsable --job-name=catchbench-merge --cpus-per-task=1 \
    --mem="${MERGE_MEM:-2G}" --time="${TIME_LIMIT:-04:00:00}" \
    ${PARTITION:+--partition="$PARTITION"} \
    --dependency=afterok:"$deps" --output="$out/logs/merge.log" "$jobdir/merge.sh")
merge=${merge%%;*}
echo "submitted array job(s) ${jobs[*]} ($shards shards) and merge job $merge; results in $out/merged" >&2
echo "$merge"
