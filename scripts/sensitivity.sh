#!/usr/bin/env bash
# The analysis choices the published study leaves open, each moved alone from the default and
# measured on the shipped study; writes STUDY/sensitivity.md (STUDY default: results/paper,
# made by `splash run --config data/paper.toml --out-dir results/paper`).
#
#   sweeps   the extra sweeps, each resumable (an interrupted one continues from its journal):
#            STUDY/sweeps/heights.h5  study mode with [sweep] heights = [1.0, 0.5, 2.0],
#                                     PER_CELL injections per cell
#            STUDY/sweeps/single.h5   single-impact mode, PER_CELL injections per cell
#            BEDS_DIR                 `splash run --config BEDS_CONFIG --out-dir BEDS_DIR`:
#                                     the study on the eight shipped beds
#   report   every variant's weighted and fits files in STUDY/sensitivity/, then the tables
#            (`splash tabulate`, `splash compare`, `splash bed-variation`) in
#            STUDY/sensitivity.md and BEDS_DIR/beds.md
#   beds     only the eight-bed part of the report (BEDS_DIR/beds.md), once BEDS_DIR is done
#   all      sweeps and report (the default)
#
# Environment (defaults in brackets): SPLASH the binary [built from this checkout], CONFIG the
# study's config [data/paper.toml], BED its bed [data/beds/paper_seed1.h5], PER_CELL
# [25], BEDS_CONFIG [data/paper-beds.toml], BEDS_DIR [results/paper-beds], THREADS
# [one per core].
# Usage: scripts/sensitivity.sh [sweeps|report|beds|all] [STUDY]
set -euo pipefail
what=${1:-all}
root=$(cd "$(dirname "$0")/.." && pwd)
study=${2:-$root/results/paper}
config=${CONFIG:-$root/data/paper.toml}
bed=${BED:-$root/data/beds/paper_seed1.h5}
per_cell=${PER_CELL:-25}
beds_config=${BEDS_CONFIG:-$root/data/paper-beds.toml}
beds_dir=${BEDS_DIR:-$root/results/paper-beds}
threads=(${THREADS:+--threads "$THREADS"})
if [[ -z ${SPLASH:-} ]]; then
    cargo build --release --quiet --manifest-path "$root/Cargo.toml"
    SPLASH=$root/target/release/splash
fi
splash=$SPLASH
sweeps=$study/sweeps
sens=$study/sensitivity
mkdir -p "$sweeps" "$sens"

# shellcheck source=scripts/config-edit.sh
source "$root/scripts/config-edit.sh"
derive() { derive_in "$@"; }

run_sweeps() {
    derive sweep "$config" "$sweeps/heights.toml" "heights=[1.0, 0.5, 2.0]" 'mode="study"' \
        "injections_per_cell=$per_cell"
    derive sweep "$config" "$sweeps/single.toml" 'mode="single-impact"' "free_flight=false" \
        "injections_per_cell=$per_cell"
    for s in heights single; do
        [[ -f $sweeps/$s.h5 ]] ||
            "$splash" inject --bed "$bed" --config "$sweeps/$s.toml" --out "$sweeps/$s.h5" \
                "${threads[@]}"
    done
    "$splash" run --config "$beds_config" --out-dir "$beds_dir" "${threads[@]}"
}

# weight_fit NAME EJECTA CONFIG [EJECTA...]: STUDY/sensitivity/NAME.{weighted,fits}.h5
weight_fit() {
    local name=$1 ejecta=$2 cfg=$3
    local w=$sens/$name.weighted.h5 f=$sens/$name.fits.h5
    "$splash" weight --ejecta "$ejecta" --config "$cfg" --out "$w" >/dev/null
    "$splash" fit --weighted "$w" --out "$f" --config "$cfg" >/dev/null
}

# The beds, each alone ([weighting] bed = k of the eight-bed sweep), and the report of what
# sets them apart: BEDS_DIR/beds.md.
run_beds() {
    local c=$sens
    local nbeds bed_args=()
    nbeds=$(sed -n '/^\[run\]/,$p' "$beds_config" | grep -o '"[^"]*\.h5"' | wc -l)
    for ((k = 0; k < nbeds; k++)); do
        derive weighting "$beds_config" "$c/bed_$k.toml" "bed=$k"
        weight_fit "bed_$k" "$beds_dir/ejecta.h5" "$c/bed_$k.toml"
        local b
        b=$(sed -n '/^\[run\]/,$p' "$beds_config" | grep -o '"[^"]*\.h5"' | sed -n "$((k + 1))p" | tr -d '"')
        [[ $b == /* ]] || b=$(dirname "$beds_config")/$b
        bed_args+=(--bed "$b" --fits "$c/bed_$k.fits.h5")
    done
    "$splash" bed-variation "${bed_args[@]}" --pooled "$beds_dir/fits.h5" \
        --single "$study/fits.h5" --out "$beds_dir/beds.md" >/dev/null
}

run_report() {
    local c=$sens
    # The fit range: forward ejection only.
    derive fit "$config" "$c/fit_35_90.toml" "angle_max=90.0"
    "$splash" fit --weighted "$study/weighted.h5" --out "$c/fit_35_90.fits.h5" \
        --config "$c/fit_35_90.toml" >/dev/null
    # The fit method: the histogram as the fraction of all ejecta per bin, the curve at the bin
    # centres (the normalisation of the published A); every bin weighing the same.
    derive fit "$config" "$c/fraction_per_bin.toml" 'angle_normalisation="fraction-per-bin"'
    derive fit "$config" "$c/unweighted.toml" 'angle_errors="unweighted"'
    for v in fraction_per_bin unweighted; do
        "$splash" fit --weighted "$study/weighted.h5" --out "$c/$v.fits.h5" \
            --config "$c/$v.toml" >/dev/null
    done
    # The bins of the angle histogram.
    for b in 2.5 10.0; do
        derive weighting "$config" "$c/bins_$b.toml" "angle_bin_width=$b"
        weight_fit "bins_$b" "$study/ejecta.h5" "$c/bins_$b.toml"
    done
    # Weighting per cell instead of per injection.
    derive weighting "$config" "$c/per_cell.toml" "per_injection=false"
    weight_fit per_cell "$study/ejecta.h5" "$c/per_cell.toml"
    # The velocity at lift-off instead of at the z0 crossing.
    derive weighting "$config" "$c/lift_off.toml" 'velocity="lift-off"'
    weight_fit lift_off "$study/ejecta.h5" "$c/lift_off.toml"
    # Single-impact counting.
    weight_fit single "$sweeps/single.h5" "$sweeps/single.toml"
    # The ejection heights of the heights sweep.
    for h in 0.5 1.0 2.0; do
        derive weighting "$sweeps/heights.toml" "$c/height_$h.toml" "height=$h"
        weight_fit "height_$h" "$sweeps/heights.h5" "$c/height_$h.toml"
    done
    run_beds

    local d="default"
    {
        echo "# The open choices of the analysis, one at a time"
        echo
        echo "Made by \`scripts/sensitivity.sh\` from the files of this folder (the study:"
        echo "\`ejecta.h5\`, \`weighted.h5\`, \`fits.h5\`), the sweeps in \`sweeps/\` (their configs beside"
        echo "them: \`heights.toml\`, \`single.toml\`, $per_cell injections per cell) and the eight-bed study"
        echo "\`$(basename "$beds_dir")/\` (\`splash run --config $(basename "$beds_config")\`). Each variant's config, weighted and fits"
        echo "files are in \`sensitivity/\`. Every figure is all ejecta, the rebound included, but"
        echo "\"bed ejecta per impact\" (bed ejecta only) and the rebound and bed mean speeds;"
        echo "values are [bootstrap 95 % interval over whole injections]. The row **$d** is the"
        echo "study as shipped: least-squares fit of the 5° histogram with Poisson errors on"
        echo "35–180°, weighting per injection, study-mode counting, the velocity at the z0"
        echo "crossing, z0 = z_b + d̄ — the published method wherever the paper states one (the"
        echo "counting, z0, the fit range θe ≥ 35° and least squares); where it does not (the"
        echo "upper end of the range, the errors of the least squares, the bins, the weighting"
        echo "per injection) the default is this project's choice. A per bin is A with the angle"
        echo "histogram as the fraction of all ejecta per bin (5°, the published bins, but in the"
        echo "rows of other bins), the normalisation the published A reads in (Table 1's"
        echo "\`A_per_bin\`: the density fit's A / bin width; the log-linear fit's likewise); the"
        echo "maximum-likelihood fit has none (its A normalises the curve on the fit range only)."
        echo
        echo "## The angle-fit range, the fit method and the bins"
        echo
        "$splash" tabulate \
            --row "**$d** (35–180°, least squares, 5° bins)=$study/fits.h5" \
            --row "35–90° (forward ejection only)=$c/fit_35_90.fits.h5" \
            --row "unweighted line through ln(histogram)=$study/fits.h5#angle_exp_loglin" \
            --row "maximum likelihood=$study/fits.h5#angle_exp_ml" \
            --row "paper's normalisation: fraction per 5° bin at bin centres=$c/fraction_per_bin.fits.h5" \
            --row "unweighted least squares on the linear histogram (a plotting program's default)=$c/unweighted.fits.h5" \
            --row "2.5° bins=$c/bins_2.5.fits.h5" \
            --row "10° bins=$c/bins_10.0.fits.h5"
        echo
        echo "## The weighting, the counting, the velocity"
        echo
        "$splash" tabulate \
            --row "**$d** (per injection, study mode, at the crossing)=$study/fits.h5" \
            --row "weighting per cell=$c/per_cell.fits.h5" \
            --row "single-impact counting ($per_cell per cell)=$c/single.fits.h5" \
            --row "velocity at lift-off=$c/lift_off.fits.h5"
        echo
        echo "## The ejection height"
        echo
        echo "One study-mode sweep recording every grain's first upward crossing of z_b + h d̄ for"
        echo "h = 1, 0.5, 2 ($per_cell injections per cell; the stopping, freeze and free-flight"
        echo "rules use the lowest height, 0.5)."
        echo
        "$splash" tabulate \
            --row "**$d** (h = 1, the shipped study)=$study/fits.h5" \
            --row "h = 1 (heights sweep)=$c/height_1.0.fits.h5" \
            --row "h = 0.5=$c/height_0.5.fits.h5" \
            --row "h = 2=$c/height_2.0.fits.h5"
        echo
        echo "The heights sweep's h = 1 records against the shipped study's injections of the same"
        echo "seeds (the first $per_cell of each cell), paired (\`splash compare --common\`):"
        echo
        "$splash" compare --reference "$study/ejecta.h5" --candidate "$sweeps/heights.h5" \
            --common --margin 0.1 | sed 1d
        echo
        echo "## The bed"
        echo
        echo "The study on the eight shipped beds, 12 injections per cell on each; every bed alone"
        echo "and the analysis of what sets them apart: \`$(basename "$beds_dir")/beds.md\`."
        echo
        "$splash" tabulate \
            --row "**$d** (bed 1 only, 100 per cell)=$study/fits.h5" \
            --row "eight beds pooled (96 per cell)=$beds_dir/fits.h5"
    } >"$study/sensitivity.md.tmp"
    mv "$study/sensitivity.md.tmp" "$study/sensitivity.md"
    echo "wrote $study/sensitivity.md and $beds_dir/beds.md"
}

case $what in
sweeps) run_sweeps ;;
report) run_report ;;
beds) run_beds ;;
all)
    run_sweeps
    run_report
    ;;
*)
    echo "usage: $0 [sweeps|report|beds|all] [STUDY]" >&2
    exit 2
    ;;
esac
