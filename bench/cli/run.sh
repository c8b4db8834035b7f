#!/usr/bin/env bash
# Whole-process measurements of `heligear sweep`: the cost of the case files,
# start-up, 1 against 2 threads, peak memory of a 10,000-case summary-only
# sweep. Needs only python3 (standard library).
# Usage: bench/cli/run.sh [CONFIG] [-- measure.py options, e.g. --runs 5]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
target="${CARGO_TARGET_DIR:-$root/target}"
config="configs/baseline.toml"
if [ $# -gt 0 ] && [ "$1" != "--" ]; then config="$1"; shift; fi
[ "${1:-}" = "--" ] && shift
heligear="${HELIGEAR:-}"   # a heligear binary to use instead of building one
if [ -z "$heligear" ]; then
    cargo build --release --quiet -p heligear-cli
    heligear="$target/release/heligear"
fi
mkdir -p "$root/target/bench-results"
exec python3 "$root/bench/cli/measure.py" --heligear "$heligear" --config "$config" \
    --work "$root/target/bench-results" "$@"
