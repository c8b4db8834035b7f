#!/usr/bin/env bash
# Whole-process measurements of `heligear sweep`, as a user runs it.
#   bench/cli/run.sh [CONFIG] [-- measure.py options, e.g. --runs 5]
#       the cost of the case files, start-up, 1 against 2 threads, peak
#       memory of a 10,000-case summary-only sweep
#   bench/cli/run.sh formats [CONFIG] [-- formats.py options, e.g. --dataset-cases 0]
#       CSV against Parquet (the time spent writing, bytes per case) and a
#       10,000-case sweep into one Parquet dataset (about 6 GB of free disk,
#       removed afterwards)
# Needs only python3 (standard library).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
target="${CARGO_TARGET_DIR:-$root/target}"
script="measure.py"
if [ "${1:-}" = "formats" ]; then script="formats.py"; shift; fi
config="configs/baseline.toml"
if [ $# -gt 0 ] && [ "$1" != "--" ]; then config="$1"; shift; fi
[ "${1:-}" = "--" ] && shift
heligear="${HELIGEAR:-}"   # a heligear binary to use instead of building one
if [ -z "$heligear" ]; then
    cargo build --release --quiet -p heligear-cli
    heligear="$target/release/heligear"
fi
mkdir -p "$root/target/bench-results"
exec python3 "$root/bench/cli/$script" --heligear "$heligear" --config "$config" \
    --work "$root/target/bench-results" "$@"
