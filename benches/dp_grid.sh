#!/usr/bin/env bash
# Grid convergence of the DP optimum (docs/optimizers.md §1.4) and its wall time and peak
# memory per grid (docs/benchmarks.md (g)): `optimize dp --json` at Δs × Δv halved together
# and each alone, with the peak resident memory from /usr/bin/time.
#
#   bash benches/dp_grid.sh [--track NAME] [--finest]
#
# --finest adds Δs = 0.5 m × Δv = 0.0125 m/s (about a minute and 2 GB).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release --quiet
E="$PWD/target/release/ecotwin"
track=sem-london-2017
finest=0
while [[ $# -gt 0 ]]; do
    case "$1" in
        --track) track="$2"; shift 2 ;;
        --finest) finest=1; shift ;;
        *) echo "unknown argument $1" >&2; exit 2 ;;
    esac
done
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
grids=("4 0.1" "2 0.05" "1 0.025" "2 0.025" "1 0.05")
if [[ $finest == 1 ]]; then grids+=("0.5 0.0125"); fi
printf '%-6s %-7s %12s %12s %9s %8s %9s %9s\n' "ds_m" "dv_mps" "dp_own_J" "resim_J" "resim_%" "wall_s" "peak_MiB" "table_MiB"
for g in "${grids[@]}"; do
    set -- $g
    /usr/bin/time -f '%M' -o "$tmp/mem" "$E" optimize --track "$track" --ds-m "$1" --dv-mps "$2" \
        --json --quiet --out "$tmp/out" > "$tmp/run.json"
    python3 - "$1" "$2" "$tmp/run.json" "$tmp/mem" <<'PY'
import json, sys
ds, dv, run, mem = sys.argv[1:5]
s = json.load(open(run))
d = s["details"]
peak_mib = int(open(mem).read().split()[-1]) / 1024
print(f'{ds:<6} {dv:<7} {d["dp_energy_j"]:12.1f} {s["energy_j"]:12.1f} {d["resim_gap_pct"]:+9.3f} '
      f'{s["wall_s"]:8.2f} {peak_mib:9.0f} {d["table_bytes"] / 2**20:9.0f}'
      + ("" if s["feasible"] else "  INFEASIBLE"))
PY
done
