#!/usr/bin/env bash
# Re-runs the commands behind the figures in docs/ and prints their output, so that a stale
# number can be caught: compare what this prints with the docs it names.
#
#   bash docs/refresh.sh            # every section
#   bash docs/refresh.sh fastsim    # only the sections whose name contains "fastsim"
#
# Each section is one function `section_<name>` that prints the doc it belongs to and runs
# its commands. To add one, append a function below (keep it to what your docs show); the
# runner picks up every `section_*` function (in alphabetical order of their names).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release --quiet
E=target/release/ecotwin

say() { printf '\n=== %s\n' "$*"; }
run() { printf '$ %s\n' "$*"; "$@"; }

section_guide_backward() {
    say "docs/guide.md §4: backward mode on UDDS"
    run "$E" simulate --vehicle compact-bev --cycle benches/data/udds.csv
}

section_guide_errors() {
    say "docs/guide.md §6: errors (each of these fails on purpose)"
    local d
    d="$(mktemp -d)"
    "$E" vehicle show sem-uc | sed 's/^vehicle_mass_kg = .*/vehicle_mass_kg = -92.0/' > "$d/bad.toml"
    (cd "$d" && "$OLDPWD/$E" simulate --vehicle bad.toml 2>&1 || true)
    (cd "$d" && "$OLDPWD/$E" simulate --cycle nope.csv 2>&1 || true)
    "$E" simulate --step-s 1e-4 --out "$d/x.csv" 2>&1 || true
    rm -rf "$d"
}

section_validation_fastsim() {
    say "docs/validation.md §6 and docs/benchmarks.md (b), (b2): FASTSim 3.1.0 on UDDS, like for like, and the CLI"
    run bash benches/fastsim_udds.sh --reps 50 --cli 300
}

section_fuzzing() {
    say "docs/fuzzing.md: corpus replay"
    run cargo test --release --quiet --test fuzz_corpus
}

section_robustness() {
    say "docs/robustness.md: the A/B/C table and the closed-loop policy against the plan"
    local t c
    for t in sem-london-2017 brooklands-like; do
        for c in "imposed none" "cue none" "cue light" "own none" "own light" "cue heavy" "own heavy"; do
            set -- $c
            run "$E" robustness --track "$t" --driver "$1" --traffic "$2" --runs 200 --seed 1 --json
        done
        run "$E" optimize --robust --track "$t" --robust-driver cue --robust-traffic none --out "$(mktemp -d)"
    done
    run "$E" optimize --robust --robust-driver cue --robust-traffic light --out "$(mktemp -d)" || true
    run "$E" optimize ga --robust --robust-driver cue --robust-traffic none --out "$(mktemp -d)"
    for t in sem-london-2017 brooklands-like; do
        run "$E" robustness --study --track "$t" --runs 200 --seed 1 --study-plot "docs/figures/robustness-study-$t.png"
    done
    run "$E" robustness --driver cue --traffic light --runs 10 --trace-run 2 --trace-out "$(mktemp -d)/d.csv" --plot docs/figures/robustness-disturbed-lap.png
}

section_robustness_policy() {
    say "docs/robustness.md: the closed-loop policy against the plan and re-planning, its robust margin, a disturbed lap"
    local t c
    for t in sem-london-2017 brooklands-like; do
        for c in "imposed none" "imposed light" "imposed heavy" "cue light" "cue heavy"; do
            set -- $c
            run "$E" robustness --track "$t" --strategy dp --driver "$1" --traffic "$2" --runs 200 --seed 1 --json
            run "$E" robustness --track "$t" --policy dp --driver "$1" --traffic "$2" --runs 200 --seed 1 --json
            run "$E" robustness --track "$t" --policy replan --driver "$1" --traffic "$2" --runs 200 --seed 1 --json
        done
    done
    for t in sem-london-2017 brooklands-like; do
        for c in "imposed light" "cue light" "cue heavy"; do
            set -- $c
            run "$E" optimize dp --robust --robust-policy --track "$t" --robust-driver "$1" --robust-traffic "$2" --out "$(mktemp -d)"
        done
    done
    run "$E" robustness --policy dp --driver cue --traffic light --runs 10 --trace-run 2 --trace-out "$(mktemp -d)/d.csv" --plot docs/figures/robustness-disturbed-lap-policy.png
}

section_optimizers() {
    say "docs/optimizers.md §1-4 and docs/benchmarks.md (g): the DP, compare on three laps, races, the GA tables"
    local d
    d="$(mktemp -d)"
    for t in sem-london-2017 sem-london-2018; do
        run "$E" optimize compare --quiet --track "$t" --out "$d/$t"
    done
    run "$E" optimize compare --quiet --track brooklands-like --reference reference-brooklands --out "$d/brooklands"
    run "$E" optimize --quiet --laps 3 --out "$d/race3"
    run "$E" optimize --quiet --laps 3 --lap-stop --stop-position-m 800 --stop-dwell-s 5 --out "$d/race3s"
    for i in time distance; do
        for s in 1 2 3; do
            run "$E" optimize ga --quiet --index "$i" --seed "$s" --out "$d/ga" | sed -n 3,7p
        done
        run "$E" optimize ga --quiet --track brooklands-like --reference reference-brooklands --index "$i" --out "$d/ga" | sed -n 3,7p
    done
    run "$E" optimize ga --quiet --generations 1000 --out "$d/ga" | sed -n 3,4p
    run bash benches/dp_grid.sh --finest
    rm -rf "$d"
}

section_validation_rakata() {
    say "docs/validation.md §7.1 (RAKATA) and docs/measurement.md (Forward mode, Laps, Forward-mode fit): the SEM car on the RAKATA log, before and after calibrating backward and forward"
    local D=../shared/data/real/rakata-sem-urban d
    if [[ ! -f "$D/datalog22nov.csv" ]]; then
        echo "skipped: $D not found (the RAKATA log lives outside the repository)"
        return
    fi
    d="$(mktemp -d)"
    run "$E" compare --vehicle sem-uc --mapping rakata-sem --telemetry "$D/datalog22nov.csv"
    for fx in rolling,drivetrain_loss aero aux; do
        run "$E" calibrate --vehicle sem-uc --mapping rakata-sem --telemetry "$D/datalog22nov.csv" --effects "$fx" --out "$d/cal-$fx.toml"
        run "$E" compare --vehicle "$d/cal-$fx.toml" --mapping rakata-sem --telemetry "$D/datalog22nov.csv"
    done
    # forward mode: the default parameters, then with the drag area and the duty, then the Huber loss
    run "$E" calibrate --mode forward --vehicle sem-uc --mapping rakata-sem --telemetry "$D/datalog22nov.csv" --out "$d/cal.toml" --plot "$d/fig"
    cp "$d/fig/forward-datalog22nov-1.png" docs/figures/rakata-forward-fit.png
    run "$E" compare --vehicle "$d/cal.toml" --mapping rakata-sem --telemetry "$D/datalog22nov.csv"
    run "$E" optimize --vehicle "$d/cal.toml" --out "$d/opt"
    run "$E" calibrate --mode forward --vehicle sem-uc --mapping rakata-sem --telemetry "$D/datalog22nov.csv" --params mass_kg,torque_constant_nm_per_a,max_current_a,crr,cda_m2,duty_max --out "$d/cal6.toml"
    run "$E" calibrate --mode forward --vehicle sem-uc --mapping rakata-sem --telemetry "$D/datalog22nov.csv" --params mass_kg,torque_constant_nm_per_a,gear_ratio,max_current_a --out "$d/cal-gear.toml"
    run "$E" calibrate --mode forward --vehicle sem-uc --mapping rakata-sem --telemetry "$D/datalog22nov.csv" --params mass_kg,torque_constant_nm_per_a,max_current_a,crr,cornering_drag_per_n --out "$d/cal-corner.toml"
    run "$E" calibrate --mode forward --vehicle sem-uc --mapping rakata-sem --telemetry "$D/datalog22nov.csv" --loss huber --out "$d/cal-huber.toml"
    # the standby draw, identified from the zero-throttle rows, with the default four
    run "$E" calibrate --mode forward --vehicle sem-uc --mapping rakata-sem --telemetry "$D/datalog22nov.csv" --params mass_kg,torque_constant_nm_per_a,max_current_a,crr,standby_current_a --out "$d/cal-standby.toml"
    run "$E" compare --vehicle "$d/cal-standby.toml" --mapping rakata-sem --telemetry "$D/datalog22nov.csv"
    rm -rf "$d"
}

section_validation_bmw() {
    say "docs/validation.md (BMW i3 leave-one-trip-out) and docs/measurement.md (trip-level mass, logged loads): the 16 development trips"
    local D=../shared/data/real/bmw-i3 d f
    if [[ ! -f "$D/TripA01.csv" ]]; then
        echo "skipped: $D not found (the BMW i3 logs live outside the repository)"
        return
    fi
    d="$(mktemp -d)"
    for f in "$D"/Trip*.csv; do ln -s "$(cd "$(dirname "$f")" && pwd)/$(basename "$f")" "$d/"; done
    local e="$PWD/$E"
    (
        cd "$d"
        run "$e" diagnose --vehicle bmw-i3 --mapping bmw-i3 --ignore-logged-loads --telemetry TripA01.csv | sed '/^data corrections/,$d'
        run "$e" compare --vehicle bmw-i3 --mapping bmw-i3 --telemetry Trip*.csv
        run "$e" calibrate --vehicle bmw-i3 --mapping bmw-i3 --telemetry Trip*.csv --out cal.toml
        run "$e" calibrate --vehicle bmw-i3 --mapping bmw-i3 --telemetry Trip*.csv --effects road_load,aux --trip-payload-sd-kg 100 --out cal-payload.toml
        for fx in road_load,aux aux aux,ambient_road_load road_load,aux,ambient_road_load; do
            run "$e" calibrate --vehicle bmw-i3 --mapping bmw-i3 --telemetry Trip*.csv --effects "$fx" --cv loo --out "cal-$fx.toml"
        done
        run "$e" calibrate --vehicle bmw-i3 --mapping bmw-i3 --telemetry Trip*.csv --cv loo --out cal-default.toml
        run "$e" explain --vehicle bmw-i3 --mapping bmw-i3 --telemetry Trip*.csv --test 2,4,6,8,10,12,14,16 --out explained-odd.toml
        # the loop's second step on all 16: its default choice (first line) and the inner cross-validation
        run "$e" explain --vehicle bmw-i3 --mapping bmw-i3 --telemetry Trip*.csv --max-steps 1 --out step1.toml
        run "$e" calibrate --vehicle step1.toml --mapping bmw-i3 --telemetry Trip*.csv --out step2.toml
        # the whole loop once per held-out trip: about 35 min on 2 cores
        run "$e" explain --vehicle bmw-i3 --mapping bmw-i3 --telemetry Trip*.csv --cv loo --out explained.toml
    )
    rm -rf "$d"
}

section_measurement_dev1() {
    say "docs/measurement.md §3 (diagnose on the first development set, case_03)"
    local D=../shared/data/hidden-effects-dev
    if [[ ! -d "$D/case_03" ]]; then
        echo "skipped: $D not found (the development cases live outside the repository)"
        return
    fi
    local e="$PWD/$E"
    (cd "$D" && run "$e" diagnose --vehicle case_03/vehicle.json --telemetry case_03/trip_01.csv case_03/trip_02.csv case_03/trip_03.csv | sed '/^data corrections/,$d')
}

section_measurement_dev() {
    say "docs/measurement.md (leave-one-trip-out, repeating the loop, explain): hidden-effects-dev-v2 cases 02 and 08"
    local D=../shared/data/hidden-effects-dev-v2 d
    if [[ ! -d "$D/case_08" ]]; then
        echo "skipped: $D not found (the development cases live outside the repository)"
        return
    fi
    d="$(mktemp -d)"
    local e="$PWD/$E"
    (
        cd "$D"
        run "$e" calibrate --vehicle case_02/vehicle.json --telemetry case_02/trip_*.csv --cv loo --out "$d/cv.toml"
        run "$e" calibrate --vehicle case_08/vehicle.json --telemetry case_08/trip_0*.csv --out "$d/step1.toml"
        run "$e" calibrate --vehicle "$d/step1.toml" --telemetry case_08/trip_0*.csv --out "$d/step2.toml"
        run "$e" diagnose --vehicle "$d/step2.toml" --telemetry case_08/trip_0*.csv
        run "$e" explain --vehicle case_08/vehicle.json --telemetry case_08/trip_0*.csv --test 4 --out "$d/explained.toml"
        run "$e" explain --vehicle case_08/vehicle.json --telemetry case_08/trip_0*.csv --out "$d/explained.toml"
        run "$e" explain --vehicle case_08/vehicle.json --telemetry case_08/trip_0*.csv --cv loo --out "$d/explained.toml"
    )
    rm -rf "$d"
}

section_sim_effects() {
    say "docs/validation.md §7.2, docs/measurement.md (Effects in the simulations) and docs/guide.md (backward mode): the calibrated twin's backward run"
    local D=../shared/data/hidden-effects-dev-v2 d
    if [[ ! -d "$D/case_02" ]]; then
        echo "skipped: $D not found (the development cases live outside the repository)"
        return
    fi
    run python3 scripts/sim-effects-check.py "$D" "$E"
    run python3 scripts/sim-effects-check.py ../shared/data/hidden-effects-dev "$E"
    d="$(mktemp -d)"
    run "$E" synth --vehicle minibus-ev --effect aux --param extra_w=1500 --trips 4 --out "$d/synth-aux" | tail -1
    run "$E" calibrate --vehicle "$d/synth-aux/vehicle.json" --telemetry "$d"/synth-aux/trip_*.csv --out "$d/minibus-cal.toml" | tail -4
    run "$E" simulate --vehicle "$d/minibus-cal.toml" --cycle udds | head -9
    run "$E" simulate --vehicle "$d/synth-aux/vehicle.json" --cycle udds | head -2
    "$E" vehicle show bmw-i3 > "$d/i3-heater.toml"
    printf '\n[[effect]]\nname = "heater"\nparams = { heat_w_per_k = 60.0, cool_w_per_k = 20.0 }\n' >> "$d/i3-heater.toml"
    run "$E" simulate --vehicle "$d/i3-heater.toml" --cycle udds --ambient-c -5 | head -7
    rm -rf "$d"
}

section_validation_regen_limit() {
    say "docs/validation.md §7 (a regeneration limit): seed 21 with the extra effect, both loops, and the cap without speed smoothing (about 25 min)"
    local d c
    d="$(mktemp -d)"
    run python3 tools/hidden-gen/generate.py --cases 60 --seed 21 --out "$d/gen21" --two-effect-fraction 0.2 --trips 4 --extra-effects regen_limit | tail -3
    run bash scripts/score-hidden-effects.sh "$d/gen21" "$E" | tail -16
    SCORE_LOOP=explain run bash scripts/score-hidden-effects.sh "$d/gen21" "$E" | tail -16
    printf '[speed_smoothing]\nenabled = false\n' > "$d/nosmooth.toml"
    for c in case_037 case_038 case_057; do
        run "$E" calibrate --vehicle "$d/gen21/$c/vehicle.json" --telemetry "$d/gen21/$c"/trip_0*.csv --effects regen_limit --out "$d/x.toml" | grep max_w
        run "$E" calibrate --vehicle "$d/gen21/$c/vehicle.json" --telemetry "$d/gen21/$c"/trip_0*.csv --effects regen_limit --corrections "$d/nosmooth.toml" --out "$d/x.toml" | grep max_w
    done
    rm -rf "$d"
}

section_validation_generator() {
    say "docs/validation.md (independent generator): seeds 6 to 11 scored (the repeated loop, and seeds 8 to 11 with explain), and the cornering fits against the energy window (about 100 min)"
    local d c w
    d="$(mktemp -d)"
    for seed in 6 7 8 9 10 11; do
        run python3 tools/hidden-gen/generate.py --cases 120 --seed "$seed" --out "$d/gen$seed" --two-effect-fraction 0.2 --trips 4 | tail -3
        run bash scripts/score-hidden-effects.sh "$d/gen$seed" "$E" | tail -16
    done
    for seed in 8 9 10 11; do
        SCORE_LOOP=explain run bash scripts/score-hidden-effects.sh "$d/gen$seed" "$E" | tail -16
    done
    SCORE_LOOP=explain run bash scripts/score-hidden-effects.sh ../shared/data/hidden-effects-dev-v2 "$E" | tail -16
    for c in gen7/case_012 gen6/case_021 gen7/case_002; do
        for w in 60 300 3600; do
            run "$E" calibrate --vehicle "$d/$c/vehicle.json" --telemetry "$d/$c"/trip_0*.csv --effects cornering --window-s "$w" --out "$d/x.toml" | grep drag_per_n
        done
    done
    rm -rf "$d"
}

filter="${1:-}"
for f in $(declare -F | awk '{print $3}' | grep '^section_'); do
    if [[ -z "$filter" || "$f" == *"$filter"* ]]; then
        "$f"
    fi
done
