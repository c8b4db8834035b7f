#!/usr/bin/env bash
# Every check of heligear, in the order CI runs them. Fails on the first failure.
#   bash scripts/test-all.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# Each step prints the seconds since the start, to see where a run's time goes.
step() { printf '\n==> %s (%d s)\n' "$*" "$SECONDS"; }

step "cargo fmt --check"
cargo fmt --all --check

step "cargo clippy (all targets, warnings denied)"
cargo clippy --workspace --exclude heligear-py --all-targets -- -D warnings

step "cargo test (core, CLI, doctests)"
cargo test --workspace --exclude heligear-py

step "cargo doc (warnings denied)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --exclude heligear-py --no-deps

if [ -f scripts/test-python.sh ]; then
  step "Python wheel and pytest"
  bash scripts/test-python.sh
fi

step "all checks passed"
