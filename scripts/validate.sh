#!/usr/bin/env bash
# The numerical validations of the injection stage, as long runs (hours on 2 cores), each
# written into OUT (default: validation/):
#   stop       the stopping rule: check-stop on 200 single-impact injections (3 per cell, 200
#              spread over the 216) and 50 study-mode injections, each run on to twice its stop
#              time and at least 50 ms more
#   dt         time-step convergence: 216 single-impact injections at dt and at dt/2, compared
#   bench      the sweep benchmark, single-impact and study mode, on 1 and 2 threads
# Usage: scripts/validate.sh [stop|dt|bench|all] [OUT]
set -euo pipefail
what=${1:-all}
out=${2:-validation}
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
splash="$root/target/release/splash"
bed="$root/data/beds/paper_seed1.h5"

# A copy of a preset with some [section] keys replaced: derive SRC OUT key=value...
derive() {
    local src=$1 dst=$2
    shift 2
    cp "$src" "$dst"
    for kv in "$@"; do
        local k=${kv%%=*} v=${kv#*=}
        sed -i "s|^$k = [^#]*|$k = $v |" "$dst"
    done
}

if [[ $what == stop || $what == all ]]; then
    "$splash" check-stop --bed "$bed" --config "$root/data/single-impact.toml" \
        --per-cell 3 --sample 200 --out "$out/stop_single_impact.csv" | tee "$out/stop_single_impact.md"
    "$splash" check-stop --bed "$bed" --config "$root/data/paper.toml" \
        --per-cell 1 --sample 50 --out "$out/stop_study.csv" | tee "$out/stop_study.md"
fi

if [[ $what == dt || $what == all ]]; then
    derive "$root/data/single-impact.toml" "$out/dt.toml" injections_per_cell=3
    derive "$out/dt.toml" "$out/dt_half.toml" steps_per_contact=40.0
    "$splash" inject --bed "$bed" --config "$out/dt.toml" --out "$out/dt.h5"
    # The bed was relaxed at dt; at rest, it is a valid start at dt/2 too.
    "$splash" inject --bed "$bed" --config "$out/dt_half.toml" --allow-bed-mismatch \
        --out "$out/dt_half.h5"
    "$splash" compare --reference "$out/dt.h5" --candidate "$out/dt_half.h5" | tee "$out/dt.md"
fi

if [[ $what == bench || $what == all ]]; then
    for mode in single-impact study; do
        for threads in 1 2; do
            "$splash" bench --sweep --bed "$bed" --config "$root/data/paper.toml" \
                --mode "$mode" --per-cell 2 --threads "$threads" | tee "$out/bench_${mode}_${threads}.txt"
        done
    done
fi
