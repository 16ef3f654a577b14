#!/usr/bin/env bash
# Side-by-side check of the bus's battery-ageing projection against NREL BLAST-Lite 1.1.1
# on the same one-day SoC/temperature profiles (docs/validation.md §9).
# Installs blast-lite in target/blast-venv, writes the profiles with the bus_day_profile
# example, and prints the comparison table.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=target/blast-venv
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
fi
"$VENV/bin/pip" install --quiet "blast-lite==1.1.1"
OUT=target/blast-check
mkdir -p "$OUT"
cargo build --release --quiet --example bus_day_profile
for p in nominal gentle; do
    ./target/release/examples/bus_day_profile --policy "$p" --out "$OUT/bus-day-$p.csv" > "$OUT/bus-day-$p.json"
done
"$VENV/bin/python" benches/blast_lite_check.py "$OUT"
