#!/usr/bin/env python3
"""A calibrated twin's backward simulation against the true energy of a trip it never saw.

    python3 scripts/sim-effects-check.py DATA_DIR [ECOTWIN]

DATA_DIR is a hidden-effect set (../shared/data/hidden-effects-dev-v2, or one made by
tools/hidden-gen): case_NN/ with vehicle.json and trip_KK.csv, and answers/case_NN.json with
each trip's true battery terminal energy. For every case:

1. `ecotwin explain --out` (the measurement loop: diagnose, add the top effect, calibrate,
   repeat) on every trip but the last;
2. `ecotwin simulate --cycle LAST_TRIP.csv --speed-smoothing-s 1 --ambient-c T` (T: the
   trip's logged ambient temperature, constant within a trip; the speed smoothed as in
   docs/validation.md §5) with the nominal vehicle and with the calibrated file:
   a backward run on the logged speed and elevation, which models the file's effects that
   are properties of the vehicle (docs/measurement.md, "Effects in the simulations");
3. both terminal energies against the answer key's true terminal energy of that trip, and,
   for scale, the model energy of `ecotwin compare` with the calibrated file on the same
   trip (the measurement model, with its own treatment of the log: speed smoothing, the
   heading sources, the corrections), also against the truth.

The answer keys are read only here, to score. Prints one line per case and the mean |error|.
"""
import csv, glob, json, os, subprocess, sys, tempfile

data_dir = sys.argv[1]
binary = sys.argv[2] if len(sys.argv) > 2 else "target/release/ecotwin"


def run(args):
    r = subprocess.run([binary, *args], capture_output=True, text=True)
    if r.returncode:
        sys.exit(f"ecotwin {' '.join(args)}: {r.stderr.strip()}")
    return r


def simulate(vehicle, trip, ambient_c):
    r = run(["simulate", "--vehicle", vehicle, "--cycle", trip, "--speed-smoothing-s", "1",
             "--ambient-c", f"{ambient_c:.2f}", "--json"])
    return json.loads(r.stdout)


def mean_ambient_c(trip):
    with open(trip) as f:
        values = [float(row["ambient_temp_c"]) for row in csv.DictReader(f)]
    return sum(values) / len(values)


rows = []
with tempfile.TemporaryDirectory() as tmp:
    for a in sorted(glob.glob(os.path.join(data_dir, "answers", "*.json"))):
        ans = json.load(open(a))
        case = os.path.basename(a)[:-5]
        d = os.path.join(data_dir, case)
        trips = sorted(glob.glob(os.path.join(d, "trip_*.csv")))
        if len(trips) < 2:
            continue
        nominal = os.path.join(d, "vehicle.json")
        cal = os.path.join(tmp, f"{case}.toml")
        run(["explain", "--vehicle", nominal, "--telemetry", *trips[:-1], "--out", cal])
        last = trips[-1]
        true_j = ans["trips"][-1]["energy_j"]
        t = mean_ambient_c(last)
        bare = simulate(nominal, last, t)
        twin = simulate(cal, last, t)
        e0 = 100.0 * (bare["energy_j"] / true_j - 1.0)
        e1 = 100.0 * (twin["energy_j"] / true_j - 1.0)
        cmp = json.loads(run(["compare", "--vehicle", cal, "--telemetry", last, "--json"]).stdout)
        e2 = 100.0 * (cmp["trips"][0]["energy_model_j"] / true_j - 1.0)
        hidden = ans.get("effect") or "+".join(ans.get("effects", []))
        modelled = ",".join(twin.get("effects_modelled", [])) or "-"
        left = ",".join(x.split(":")[0] for x in twin.get("effects_left_out", [])) or "-"
        rows.append((e0, e1, e2))
        print(f"{case}  hidden {hidden:<22} modelled {modelled:<22} left out {left:<12} "
              f"{os.path.basename(last)} at {t:5.1f} °C  nominal {e0:+6.2f} %  "
              f"calibrated {e1:+6.2f} %  (compare {e2:+6.2f} %)")
if not rows:
    sys.exit(f"no case in {data_dir}")
m0 = sum(abs(r[0]) for r in rows) / len(rows)
m1 = sum(abs(r[1]) for r in rows) / len(rows)
m2 = sum(abs(r[2]) for r in rows) / len(rows)
print(f"{len(rows)} cases: mean |terminal energy error| of the held-out trip, nominal "
      f"{m0:.2f} % -> calibrated {m1:.2f} % (compare's model with the calibrated file "
      f"{m2:.2f} %)")
