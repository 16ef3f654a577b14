#!/usr/bin/env python3
"""The cornering drag's signature against the truth, on sets made by tools/hidden-gen.

    python3 scripts/cornering-signature.py DATA_DIR[,DATA_DIR...] [ECOTWIN]

For every single-effect cornering case, the model's cornering energy at the answer key's TRUE
drag (1/C_α) is compared with the true cornering energy of the same trips: the summed
difference of `compare`'s `energy_model_j` with and without the effect, over the summed
`energy_j - nominal_energy_j` of the answer key. A ratio of 1 means the signature (m·v²·κ)²
of 1 Hz logs carries the true loss; above 1, the fitted drag comes out low in proportion.
The answer keys are read only here (docs/measurement.md §2, "Curvature").
"""
import glob, json, os, statistics, subprocess, sys, tempfile

dirs = sys.argv[1].split(",")
binary = sys.argv[2] if len(sys.argv) > 2 else "target/release/ecotwin"


def model_j(vehicle, trip):
    r = subprocess.run([binary, "compare", "--vehicle", vehicle, "--telemetry", trip, "--json"],
                       capture_output=True, text=True)
    if r.returncode:
        sys.exit(f"compare {trip}: {r.stderr.strip()}")
    return json.loads(r.stdout)["trips"][0]["energy_model_j"]


ratios = []
with tempfile.TemporaryDirectory() as tmp:
    for d in dirs:
        for a in sorted(glob.glob(os.path.join(d, "answers", "*.json"))):
            ans = json.load(open(a))
            if ans.get("effect") != "cornering" or "nominal_energy_j" not in ans["trips"][0]:
                continue
            case = os.path.join(d, os.path.basename(a)[:-5])
            nominal = os.path.join(case, "vehicle.json")
            # the nominal vehicle as TOML, with the effect at its true size
            shown = subprocess.run([binary, "calibrate", "--vehicle", nominal, "--telemetry",
                                    *sorted(glob.glob(os.path.join(case, "trip_*.csv"))),
                                    "--effects", "cornering", "--out",
                                    os.path.join(tmp, "fit.toml"), "--json"],
                                   capture_output=True, text=True)
            if shown.returncode:
                sys.exit(f"calibrate {case}: {shown.stderr.strip()}")
            text = open(os.path.join(tmp, "fit.toml")).read()
            head = text[:text.index("[[effect]]")]
            c = 1.0 / ans["params"]["cornering_stiffness_n_per_rad"]
            true_v = os.path.join(tmp, "true.toml")
            open(true_v, "w").write(
                head + f'[[effect]]\nname = "cornering"\n\n[effect.params]\ndrag_per_n = {c!r}\n')
            num = den = 0.0
            for t in ans["trips"]:
                trip = os.path.join(case, f"trip_{t['trip']:02d}.csv")
                num += model_j(true_v, trip) - model_j(nominal, trip)
                den += t["energy_j"] - t["nominal_energy_j"]
            ratios.append(num / den)
            print(f"{case}: 1/C_α {c:.3e} rad/N, model ÷ true cornering energy {num / den:.3f}")
if not ratios:
    sys.exit("no single-effect cornering case with nominal_energy_j in its answer key")
print(f"{len(ratios)} cases: mean ratio {statistics.mean(ratios):.3f}, "
      f"range {min(ratios):.3f}-{max(ratios):.3f}")
