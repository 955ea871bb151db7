#!/usr/bin/env bash
# One SLURM array task per inject shard: task I runs `splash inject --shard I/SHARDS`. Submitted
# by pipeline/slurm/submit.sh (sbatch --array=0-(SHARDS-1)) with SPLASH, CONFIG, BED, SHARDS and
# OUT in the environment. A task that is killed (time limit, preemption) resumes from its journal
# when resubmitted: `sbatch --array=I --export=ALL,... array.sbatch`.
#SBATCH --job-name=splash-inject
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=24:00:00
#SBATCH --output=splash-inject-%A_%a.log
set -euo pipefail
: "${SPLASH:?}" "${CONFIG:?}" "${BED:?}" "${SHARDS:?}" "${OUT:?}"
I="${SLURM_ARRAY_TASK_ID:?run this as an array job: sbatch --array=0-$((SHARDS - 1))}"
mkdir -p "$OUT/shards"
exec "$SPLASH" inject --bed "$BED" --config "$CONFIG" --shard "$I/$SHARDS" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --out "$OUT/shards/ejecta-$I-of-$SHARDS.h5"
