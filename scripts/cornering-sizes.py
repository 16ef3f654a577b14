#!/usr/bin/env python3
"""The fitted cornering drag against the truth, on sets made by tools/hidden-gen.

    python3 scripts/cornering-sizes.py DATA_DIR [ECOTWIN]

For every single-effect cornering case: `ecotwin calibrate --effects cornering` on the case's
trips, and the fitted drag_per_n against the answer key's 1/C_alpha, with the case's logger
noise scale and the note of the errors-in-variables correction (docs/measurement.md §2, "The
noise of the product"). The answer keys are read only here, to score; nothing in the tool
reads them. Prints one line per case and the count within +-25 %.
"""
import glob, json, os, subprocess, sys, tempfile

data_dir = sys.argv[1]
binary = sys.argv[2] if len(sys.argv) > 2 else "target/release/ecotwin"
errors = []
with tempfile.TemporaryDirectory() as tmp:
    for a in sorted(glob.glob(os.path.join(data_dir, "answers", "*.json"))):
        ans = json.load(open(a))
        if ans.get("effect") != "cornering":
            continue
        case = os.path.basename(a)[:-5]
        d = os.path.join(data_dir, case)
        r = subprocess.run([binary, "calibrate", "--vehicle", os.path.join(d, "vehicle.json"),
                            "--telemetry", *sorted(glob.glob(os.path.join(d, "trip_*.csv"))),
                            "--effects", "cornering", "--out", os.path.join(tmp, "fit.toml"),
                            "--json"], capture_output=True, text=True)
        if r.returncode:
            sys.exit(f"calibrate {case}: {r.stderr.strip()}")
        fit = [f for f in json.loads(r.stdout)["fitted"] if f["effect"] == "cornering"][0]
        true = 1.0 / ans["params"]["cornering_stiffness_n_per_rad"]
        err = 100.0 * (fit["value"] / true - 1.0)
        errors.append(err)
        note = fit.get("note", "")
        print(f"{case}  noise {ans.get('logger_noise_scale', 0.0):.2f}  true {true:.3e}  "
              f"fit {fit['value']:.3e} ± {fit['uncertainty']:.1e}  {err:+5.0f} %  {note}")
if not errors:
    sys.exit(f"no single-effect cornering case in {data_dir}")
within = sum(abs(e) <= 25.0 for e in errors)
median = sorted(abs(e) for e in errors)[len(errors) // 2]
mean = sum(errors) / len(errors)
print(f"within ±25 %: {within} of {len(errors)}; median |error| {median:.1f} %; mean error {mean:+.1f} %")
