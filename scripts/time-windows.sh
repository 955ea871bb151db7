#!/usr/bin/env bash
# Ejecta by ejection time: an ejecta file's bed ejecta split into windows of the time of their
# z0 crossing since the incident grain's first contact ([weighting] time_windows), weighted,
# fitted (a power law above a fitted cut-off against the log-normal, gamma, Maxwell and Lévy
# families on the same tail, by AIC) and drawn.
#
# Writes OUT_DIR/time-windows.toml (CONFIG with the windows), weighted.h5, fits.h5,
# figures/vstar_time_windows.{png,svg} and summary.txt (the windows' lines of `splash inspect`).
#
# Environment: SPLASH the binary [built from this checkout], EDGES the window edges in s
# ["[0.002, 0.005]": before 2 ms, 2-5 ms, after 5 ms].
# Usage: scripts/time-windows.sh EJECTA.h5 CONFIG OUT_DIR
set -euo pipefail
[[ $# -eq 3 ]] || { sed -n '2,12p' "$0" >&2; exit 2; }
ejecta=$1 config=$2 out=$3
root=$(cd "$(dirname "$0")/.." && pwd)
edges=${EDGES:-[0.002, 0.005]}
if [[ -z ${SPLASH:-} ]]; then
    cargo build --release --quiet --manifest-path "$root/Cargo.toml"
    SPLASH=$root/target/release/splash
fi
# shellcheck source=scripts/config-edit.sh
source "$root/scripts/config-edit.sh"
mkdir -p "$out/figures"
derive_in weighting "$config" "$out/time-windows.toml" "time_windows=$edges"
"$SPLASH" weight --ejecta "$ejecta" --config "$out/time-windows.toml" --out "$out/weighted.h5"
"$SPLASH" fit --weighted "$out/weighted.h5" --out "$out/fits.h5" >/dev/null
"$SPLASH" plot --fits "$out/fits.h5" --weighted "$out/weighted.h5" --ejecta "$ejecta" \
    --out-dir "$out/figures.tmp"
mv "$out/figures.tmp/vstar_time_windows".* "$out/figures/"
rm -rf "$out/figures.tmp"
"$SPLASH" inspect "$out/fits.h5" | grep -E '^  v_i|^    t ' >"$out/summary.txt"
echo "time-windows: $out/summary.txt, $out/figures/vstar_time_windows.png"
