#!/usr/bin/env bash
# One shard of a wair campaign per task of a Slurm job array.
#
#   sbatch --array=0-$((n - 1)) campaigns/slurm.sbatch SPEC OUTDIR
#   sbatch --dependency=afterok:<array job id> --wrap "wair-cli campaign merge OUTDIR --out OUTDIR/table"
#
# Task i of n runs `wair-cli campaign --shard i/n` into OUTDIR (shared by the tasks: every run has
# its own record file, written atomically), with one job per allocated CPU. A task that is
# requeued or rerun skips the runs it already finished. `WAIR_CLI` names the binary (default:
# `wair-cli` on PATH). scripts/slurm-campaign sets up a single-node Slurm and drives this.
#SBATCH --job-name=wair-campaign
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail
spec=${1:?usage: sbatch --array=0-(n-1) slurm.sbatch SPEC OUTDIR}
out=${2:?usage: sbatch --array=0-(n-1) slurm.sbatch SPEC OUTDIR}
i=${SLURM_ARRAY_TASK_ID:?not a job-array task: submit with --array=0-(n-1)}
n=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX + 1))}
echo "wair campaign shard $i/$n on $(hostname -s), job ${SLURM_ARRAY_JOB_ID:-?}_$i, ${SLURM_CPUS_PER_TASK:-1} CPU(s)"
exec "${WAIR_CLI:-wair-cli}" campaign --spec "$spec" --out "$out" --shard "$i/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet
