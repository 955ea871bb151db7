#!/usr/bin/env bash
# Submit the study to SLURM without Snakemake: [a bed job (generate + relax)] -> a job array of
# inject shards (array.sbatch, task = shard) -> one dependent job that merges the shards and runs
# weight, fit and plot. Prints the job ids.
#
#   SPLASH=$PWD/target/release/splash CONFIG=$PWD/data/paper.toml SHARDS=16 OUT=$PWD/out \
#       pipeline/slurm/submit.sh
#
# Environment (absolute paths are safest: jobs start in the submit folder):
#   SPLASH   the binary (default target/release/splash of this checkout)
#   CONFIG   the config (default data/paper.toml of this checkout)
#   BED      a prepared bed; empty: a first job generates and relaxes $OUT/bed.h5
#            (default the shipped bed)
#   SHARDS   array size (default 4)
#   OUT      output folder (default ./out)
#   UNTIL    "ejecta" (merge only) or "all" (merge, weight, fit, plot; default)
#   WAIT     1: block until the last job ends, and fail if it failed (sbatch --wait)
#   SBATCH_ARGS  extra sbatch options for every job, e.g. "--partition=short --account=me"
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
SPLASH="$(realpath "${SPLASH:-$root/target/release/splash}")"
CONFIG="$(realpath "${CONFIG:-$root/data/paper.toml}")"
BED="${BED-$root/data/beds/paper_seed1.h5}"
SHARDS="${SHARDS:-4}"
OUT="$(realpath -m "${OUT:-$PWD/out}")"
UNTIL="${UNTIL:-all}"
read -r -a extra <<< "${SBATCH_ARGS:-}"
mkdir -p "$OUT/shards"
[ -x "$SPLASH" ] || { echo "submit.sh: $SPLASH is not an executable; cargo build --release" >&2; exit 1; }

dep=()
if [ -z "$BED" ]; then
    bed_job=$(sbatch --parsable "${extra[@]}" --job-name=splash-bed --output="$OUT/splash-bed-%j.log" \
        --wrap "'$SPLASH' generate --config '$CONFIG' --out '$OUT/bed_raw.h5' && '$SPLASH' relax --bed '$OUT/bed_raw.h5' --config '$CONFIG' --out '$OUT/bed.h5'")
    echo "bed job $bed_job"
    BED="$OUT/bed.h5"
    dep=(--dependency="afterok:$bed_job")
fi
BED="$(realpath -m "$BED")"
array_job=$(sbatch --parsable "${extra[@]}" "${dep[@]}" --array="0-$((SHARDS - 1))" \
    --output="$OUT/splash-inject-%A_%a.log" \
    --export="ALL,SPLASH=$SPLASH,CONFIG=$CONFIG,BED=$BED,SHARDS=$SHARDS,OUT=$OUT" \
    "$here/array.sbatch")
echo "inject array job $array_job (${SHARDS} tasks)"

shards=""
for ((i = 0; i < SHARDS; i++)); do shards+=" '$OUT/shards/ejecta-$i-of-$SHARDS.h5'"; done
post="'$SPLASH' merge --out '$OUT/ejecta.h5'$shards"
if [ "$UNTIL" = all ]; then
    post+=" && '$SPLASH' weight --ejecta '$OUT/ejecta.h5' --out '$OUT/weighted.h5' --config '$CONFIG'"
    post+=" && '$SPLASH' fit --weighted '$OUT/weighted.h5' --out '$OUT/fits.h5' --table '$OUT/table1.csv'"
    post+=" && '$SPLASH' plot --fits '$OUT/fits.h5' --weighted '$OUT/weighted.h5' --ejecta '$OUT/ejecta.h5' --out-dir '$OUT/figures'"
fi
wait_opt=()
[ "${WAIT:-0}" = 1 ] && wait_opt=(--wait)
post_job=$(sbatch --parsable "${extra[@]}" "${wait_opt[@]}" --dependency="afterok:$array_job" \
    --kill-on-invalid-dep=yes --job-name=splash-post --output="$OUT/splash-post-%j.log" --wrap "$post")
echo "post job $post_job; outputs in $OUT"
