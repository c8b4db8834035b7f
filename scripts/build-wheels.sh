#!/usr/bin/env bash
# The distribution files of the Python package, built into
# <cargo target dir>/wheels (target/wheels unless CARGO_TARGET_DIR is set):
#   bash scripts/build-wheels.sh
#
# 1. maturin and ziglang (the zig toolchain, from PyPI) installed into
#    <target>/py-venv, the virtual environment of scripts/test-python.sh,
#    created when missing;
# 2. the wheel, heligear-<version>-cp39-abi3-manylinux2014_<arch>.
#    manylinux_2_17_<arch>.whl: one file for every CPython from 3.9 (pyo3's
#    stable ABI, abi3-py39), release profile, linked by zig against glibc
#    2.17 (`maturin build --zig --compatibility manylinux2014`) so that it
#    installs on any Linux with glibc 2.17 or newer. `--auditwheel check` has
#    maturin verify the library's versioned symbols and needed libraries
#    against that tag and fail, rather than relabel or bundle anything;
# 3. the sdist, heligear-<version>.tar.gz (`maturin sdist`): the binding
#    crate, heligear-core and a workspace Cargo.toml for the two, from which
#    pip builds a wheel (with Rust) where no wheel fits.
# Older heligear-* wheels and sdists in the folder are removed first, so that
# it holds exactly one of each.
#
# Needs Rust (cargo), Python 3.9+ with venv, and the PyPI registry. PYTHON
# picks the interpreter that creates the virtual environment (python3).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

# The versions the manylinux_2_17 build was checked with: zig releases have
# changed what maturin's zig driver (cargo-zigbuild) relies on, so the two
# are raised together, and only after a build and scripts/test-wheel.sh pass.
MATURIN_REQ="maturin==1.16.0"
ZIGLANG_REQ="ziglang==0.17.1"

PYTHON=${PYTHON:-python3}
TARGET_DIR=$(cargo metadata --format-version 1 --no-deps |
  "$PYTHON" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
VENV="$TARGET_DIR/py-venv"
WHEELS="$TARGET_DIR/wheels"
MANIFEST=crates/heligear-py/Cargo.toml

step "$MATURIN_REQ and $ZIGLANG_REQ in $VENV"
if ! "$VENV/bin/python" -c 'import sys' 2>/dev/null; then
  rm -rf "$VENV"
  "$PYTHON" -m venv "$VENV"
fi
VPY="$VENV/bin/python"
"$VPY" -m pip install --quiet --disable-pip-version-check "$MATURIN_REQ" "$ZIGLANG_REQ"
MATURIN="$VENV/bin/maturin"
"$MATURIN" --version
# maturin's zig driver runs zig as `python3 -m ziglang`: this environment's.
export CARGO_ZIGBUILD_PYTHON_PATH="$VPY"

mkdir -p "$WHEELS"
rm -f "$WHEELS"/heligear-*.whl "$WHEELS"/heligear-*.tar.gz

step "wheel: maturin build --release --zig --compatibility manylinux2014 --auditwheel check"
"$MATURIN" build --release --zig --compatibility manylinux2014 --auditwheel check \
  --manifest-path "$MANIFEST" --out "$WHEELS"

step "sdist: maturin sdist"
"$MATURIN" sdist --manifest-path "$MANIFEST" --out "$WHEELS"

shopt -s nullglob
wheels=("$WHEELS"/heligear-*.whl)
sdists=("$WHEELS"/heligear-*.tar.gz)
if [ "${#wheels[@]}" -ne 1 ] || [ "${#sdists[@]}" -ne 1 ]; then
  echo "expected one heligear wheel and one sdist in $WHEELS, found: ${wheels[*]} ${sdists[*]}" >&2
  exit 1
fi

step "built into $WHEELS"
basename "${wheels[0]}"
basename "${sdists[0]}"
