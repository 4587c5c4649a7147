#!/usr/bin/env bash
# The Python package's CI: a fresh venv with maturin, numpy and pytest from PyPI, one release
# build of the extension (a wheel, installed into the venv), the example and the tests.
#
#   bash python/ci.sh            (from anywhere; `.ci/run` calls it last)
#
# The build goes to the repository's target/ (set CARGO_TARGET_DIR to override), beside the
# workspace's; python/ is its own workspace, so the library and its dependencies are compiled once
# more for it (a few minutes on two cores), and only that once: maturin builds the wheel, pip
# installs the wheel without building.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(dirname "$here")"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}"
venv="$CARGO_TARGET_DIR/python-ci-venv"
wheels="$CARGO_TARGET_DIR/python-ci-wheels"

python3 -m venv --clear "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet maturin numpy pytest
rm -rf "$wheels"
"$venv/bin/maturin" build --release --manifest-path "$here/Cargo.toml" \
    --interpreter "$venv/bin/python" --out "$wheels" --compatibility linux
"$venv/bin/python" -m pip install --quiet --no-deps "$wheels"/graspforce-*.whl

cd "$here"
"$venv/bin/python" examples/trajectory.py
# Last, so that pytest's summary closes the CI log.
"$venv/bin/python" -m pytest -q tests
