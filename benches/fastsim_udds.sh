#!/usr/bin/env bash
# FASTSim 3 vs ecotwin on UDDS: wall time per simulated second, and their ratio.
#
#   bash benches/fastsim_udds.sh [--reps N] [--json] [other fastsim_udds.py options]
#
# Creates (or reuses) a virtualenv with a pinned FASTSim from PyPI, then runs
# benches/fastsim_udds.py with the arguments passed through. Run from anywhere; paths are
# relative to the repo root.
#
# Environment:
#   FASTSIM_VENV       virtualenv directory (default target/fastsim-venv, relative to the
#                      repo root unless absolute)
#   PYTHON             interpreter used to create the virtualenv (default python3, ≥ 3.10)
#   ECOTWIN_BENCH_CMD  command that times ecotwin and prints one JSON object (default
#                      `cargo run --release --quiet --example udds_backward -- --json`)
set -euo pipefail

FASTSIM_VERSION="3.1.0"

cd "$(dirname "${BASH_SOURCE[0]}")/.."
VENV="${FASTSIM_VENV:-target/fastsim-venv}"
PYTHON="${PYTHON:-python3}"
VPY="$VENV/bin/python"

if [[ ! -x "$VPY" ]] || ! "$VPY" -c 'import sys' >/dev/null 2>&1; then
    echo "fastsim_udds: creating virtualenv $VENV with $("$PYTHON" --version 2>&1)" >&2
    rm -rf "$VENV"
    mkdir -p "$(dirname "$VENV")"
    if ! "$PYTHON" -m venv "$VENV"; then
        echo "fastsim_udds: '$PYTHON -m venv' failed; on Debian/Ubuntu install python3-venv," \
             "or point PYTHON at an interpreter that has venv and ensurepip" >&2
        exit 1
    fi
fi

installed="$("$VPY" -c 'import importlib.metadata as m; print(m.version("fastsim"))' 2>/dev/null || true)"
if [[ "$installed" != "$FASTSIM_VERSION" ]]; then
    echo "fastsim_udds: installing fastsim==$FASTSIM_VERSION into $VENV" >&2
    "$VPY" -m pip install --quiet --disable-pip-version-check "fastsim==$FASTSIM_VERSION" >&2
fi

exec "$VPY" benches/fastsim_udds.py "$@"
