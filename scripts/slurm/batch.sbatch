#!/usr/bin/env bash
# One shard of a marcopolo Monte Carlo batch, as a Slurm array task.
#
#   sbatch --array=0-(N-1) scripts/slurm/batch.sbatch BIN SCENARIO A..B OUTDIR
#
# (scripts/slurm/submit.sh does this, then merges and reports.) Task I of N runs
# the seeds of A..B whose position is I mod N into OUTDIR/runs-I.jsonl. It passes
# --resume, so a task that is requeued (scontrol requeue, a node failure, a
# preemption) keeps the lines it already wrote and runs only the seeds it lacks.
# Slurm stops a task with SIGTERM; batch lets the runs in flight finish, writes
# them and exits 143.
#SBATCH --job-name=marcopolo-batch
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --cpus-per-task=1
set -euo pipefail

if [ "$#" -ne 4 ]; then
    echo "usage: sbatch --array=0-(N-1) batch.sbatch BIN SCENARIO A..B OUTDIR" >&2
    exit 2
fi
bin=$1 scenario=$2 seeds=$3 out=$4
: "${SLURM_ARRAY_TASK_ID:?batch.sbatch must run as an array task (sbatch --array=0-(N-1))}"
: "${SLURM_ARRAY_TASK_COUNT:?batch.sbatch must run as an array task (sbatch --array=0-(N-1))}"

echo "marcopolo shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT of $seeds" \
    "(job ${SLURM_ARRAY_JOB_ID:-?}_$SLURM_ARRAY_TASK_ID, restart ${SLURM_RESTART_COUNT:-0}) on $(hostname)"
exec "$bin" batch "$scenario" --seeds "$seeds" \
    --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" --resume \
    --out "$out/runs-$SLURM_ARRAY_TASK_ID.jsonl"
