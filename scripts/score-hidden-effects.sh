#!/usr/bin/env bash
# Scores `ecotwin diagnose` (and the repeated loop) on a hidden-effects development set.
#
#   scripts/score-hidden-effects.sh [DATA_DIR] [ECOTWIN]
#
# DATA_DIR defaults to ../shared/data/hidden-effects-dev-v2 (case_NN/ with vehicle.json and
# trip_KK.csv, answers/case_NN.json). For each case it runs the loop as a user would: diagnose,
# calibrate the top effect (default choice), diagnose the calibrated vehicle, ... until nothing
# is significant (at most 3 steps), and prints the effects named at each step, the mean |trip
# energy error| after each step, and the answer key. The answer keys are read only here, to
# score; nothing in the tool reads them.
set -euo pipefail
dir=${1:-../shared/data/hidden-effects-dev-v2}
bin=${2:-target/release/ecotwin}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
first_ok=0; all_ok=0; n=0
printf '%-8s %-22s %-34s %s\n' case answer "named (step by step)" "mean |trip error| % per step"
for case in "$dir"/case_*; do
  c=$(basename "$case")
  answer=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['effect'].replace('battery_r','battery_resistance'))" "$dir/answers/$c.json")
  vehicle="$case/vehicle.json"
  named=(); errs=()
  for step in 1 2 3; do
    d=$("$bin" diagnose --vehicle "$vehicle" --telemetry "$case"/trip_*.csv --json)
    top=$(python3 -c "import json,sys; t=json.load(sys.stdin)['top']; print(t or '')" <<<"$d")
    base=$(python3 -c "import json,sys; print('%.2f' % json.load(sys.stdin)['baseline_mean_abs_trip_error_pct'])" <<<"$d")
    errs+=("$base")
    [ -z "$top" ] && break
    named+=("$top")
    "$bin" calibrate --vehicle "$vehicle" --telemetry "$case"/trip_*.csv --out "$tmp/$c-$step.toml" --json >/dev/null
    vehicle="$tmp/$c-$step.toml"
  done
  got=$(IFS=+; echo "${named[*]:-none}")
  # first named effect is one of the answer's; every named effect set equals the answer's
  first=${named[0]:-none}
  sorted_got=$(tr '+' '\n' <<<"$got" | sort | paste -sd+)
  sorted_ans=$(tr '+' '\n' <<<"$answer" | sort | paste -sd+)
  n=$((n+1))
  if tr '+' '\n' <<<"$answer" | grep -qx "$first"; then first_ok=$((first_ok+1)); fi
  if [ "$sorted_got" = "$sorted_ans" ]; then all_ok=$((all_ok+1)); fi
  printf '%-8s %-22s %-34s %s\n' "$c" "$answer" "$got" "$(printf '%s → ' "${errs[@]}" | sed 's/ → $//')"
done
echo "first step names one of the hidden effects (or none): $first_ok of $n"
echo "the loop names exactly the hidden effects:            $all_ok of $n"
