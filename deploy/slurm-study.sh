#!/usr/bin/env bash
# A catchbench study on a Slurm cluster: one array task per shard, then a merge job
# that depends on all of them. Submit from the repository root:
#
#   deploy/slurm-study.sh SCENE THROWS SHARDS OUTDIR [extra study flags...]
#   e.g. deploy/slurm-study.sh scenes/paper-device-a.toml 100000 64 /scratch/$USER/study-a \
#            --estimators paper,lsq --sweep gantry.gripper_tolerance_m=0.02,0.025,0.03
#
# Each task runs `catchbench study ... --shard K/N --resume`, so a preempted or
# requeued task continues where it stopped; the merge job checks that every shard is
# there exactly once and writes results byte-identical to a single run, plus the report.
# The binary must be built first (cargo build --release -p catchbench). Nodes need no
# GPU: without one, Mesa's lavapipe renders (install mesa-vulkan-drivers).
set -euo pipefail
if [ $# -lt 4 ]; then
    sed -n '2,13p' "$0" >&2
    exit 2
fi
scene=$1 throws=$2 shards=$3 out=$4
shift 4
extra=("$@")
bin=$(pwd)/target/release/catchbench
[ -x "$bin" ] || { echo "build first: cargo build --release -p catchbench" >&2; exit 1; }
mkdir -p "$out/logs"
array=$(sbatch --parsable --job-name=catchbench-shard --array=0-$((shards - 1)) \
    --cpus-per-task="${CPUS_PER_TASK:-4}" --time="${TIME_LIMIT:-04:00:00}" --requeue \
    --output="$out/logs/shard-%a.log" \
    --wrap="$bin study '$scene' --throws $throws --shard \$SLURM_ARRAY_TASK_ID/$shards --threads \$SLURM_CPUS_PER_TASK --resume --out '$out/shard-'\$SLURM_ARRAY_TASK_ID ${extra[*]}")
sbatch --job-name=catchbench-merge --dependency=afterok:"$array" --output="$out/logs/merge.log" \
    --wrap="$bin merge $(for k in $(seq 0 $((shards - 1))); do printf "'%s/shard-%d' " "$out" "$k"; done) --out '$out/merged'"
echo "submitted array job $array ($shards shards) and its merge; results in $out/merged" >&2
