#!/usr/bin/env bash
# Regenerates this folder: a benchmark venv of its own (maturin, numpy and cvxpy from PyPI; cvxpy
# is not a dependency of the package), one release build of python/, then python/bench/bench.py
# run RUNS times (default 2; the machine is shared and noisy), each into run-K/ (results.json and
# summary.md, the tables README.md quotes).
#
#   bash results/2026-12-17-python/run.sh [--quick]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}"
venv="$CARGO_TARGET_DIR/python-bench-venv"
wheels="$CARGO_TARGET_DIR/python-bench-wheels"

python3 -m venv --clear "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet maturin numpy cvxpy
rm -rf "$wheels"
"$venv/bin/maturin" build --release --manifest-path "$repo/python/Cargo.toml" \
    --interpreter "$venv/bin/python" --out "$wheels" --compatibility linux
"$venv/bin/python" -m pip install --quiet --no-deps "$wheels"/graspforce-*.whl
"$venv/bin/python" -m pip freeze > "$here/pip-freeze.txt"
{
    echo "commit: $(git -C "$repo" rev-parse HEAD)"
    echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo "rustc: $(rustc --version)"
    echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')"
    echo "cores: $(nproc)"
    echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
} > "$here/machine.txt"
for k in $(seq 1 "${RUNS:-2}"); do
    mkdir -p "$here/run-$k"
    "$venv/bin/python" "$repo/python/bench/bench.py" --out "$here/run-$k" "$@" | tee "$here/run-$k/summary.md.tmp"
    mv "$here/run-$k/summary.md.tmp" "$here/run-$k/summary.md"
    echo "load average after run $k: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$here/machine.txt"
done
