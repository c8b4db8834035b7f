#!/usr/bin/env bash
# Peak memory and wall time of planning (validating) a Monte Carlo study of
# configs/monte-carlo.toml at 20,000, 100,000 and 1,000,000 samples (more than the 10,000 a study holds):
# `heligear params` validates every sample before it prints the base case.
# Peak resident set from GNU time (%M, kilobytes; /usr/bin/time); bytes a
# sample are the growth of the peak past the first count. Run from the
# repository.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build -q --release -p heligear-cli
bin=target/release/heligear
printf '%-10s %10s %12s %16s\n' samples wall_s peak_MB bytes_per_sample
base_kb=""
for n in ${SAMPLES:-20000 100000 1000000}; do
  out=$( { /usr/bin/time -f '%e %M' "$bin" params configs/monte-carlo.toml \
             --set "monte_carlo.samples=$n" > /dev/null; } 2>&1 | tail -1 )
  read -r wall kb <<< "$out"
  [ -z "$base_kb" ] && base_kb=$kb && base_n=$n
  per=$(awk -v kb="$kb" -v b="$base_kb" -v n="$n" -v bn="$base_n" \
        'BEGIN { if (n > bn) printf "%.1f", (kb - b) * 1024 / (n - bn); else print "-" }')
  printf '%-10s %10s %12.1f %16s\n' "$n" "$wall" "$(awk -v kb="$kb" 'BEGIN{print kb/1024}')" "$per"
done
