#!/usr/bin/env python3
"""Independent hidden-effect telemetry generator (pure Python 3.11 standard library).

    python3 tools/hidden-gen/generate.py --cases N --seed S --out DIR [--two-effect-fraction F]
                                         [--trips K] [--jobs J] [--clean]

Writes DIR/case_NNN/{vehicle.json, trip_KK.csv} and DIR/answers/case_NNN.json in the layout of
the hidden-effects development set (v2). Every case is drawn from its own random stream
(seeded by S and the case number), so the output is the same for a given seed whatever the
number of jobs. See README.md next to this file for the models and the effect sizes.
"""

import argparse
import json
import math
import multiprocessing
import os
import random
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from cases import (EFFECTS, EXTRA_EFFECTS, POWER_CAP_W, case_labels, draw_effect,  # noqa: E402
                   draw_vehicle)
from route import random_route  # noqa: E402
from sensors import HEADER, log_rows  # noqa: E402
from trip import PackLimit, Truth, draw_driver, drive  # noqa: E402

AMBIENT_RANGE_C = (-5.0, 30.0)
DURATION_RANGE_S = (620.0, 1470.0)
NOISE_SCALE_RANGE = (0.7, 1.4)
VERSION = "hidden-gen 2"


def _ambients(rng, n_trips):
    """One ambient temperature per trip, stratified over the range so that the trips of a case
    span cold and warm days, shuffled."""
    lo, hi = AMBIENT_RANGE_C
    w = (hi - lo) / n_trips
    temps = [lo + w * (k + rng.random()) for k in range(n_trips)]
    rng.shuffle(temps)
    return temps


def make_case(seed, index, label, n_trips, clean):
    """Draw one case; returns (vehicle dict, answer dict, {trip file name: csv text}).

    A draw whose drive would need more power than its pack can deliver (trip.PackLimit) is
    drawn again from the next random stream; every other case is as before."""
    for attempt in range(20):
        try:
            return _draw_case(seed, index, label, n_trips, clean, attempt)
        except PackLimit:
            continue
    raise RuntimeError(f"case {index}: 20 draws all exceed their pack's power")


def _draw_case(seed, index, label, n_trips, clean, attempt):
    suffix = f":{attempt}" if attempt else ""
    rng = random.Random(f"hidden-gen:{seed}:{index}{suffix}")
    cls, veh = draw_vehicle(rng)
    effects = {name: draw_effect(rng, name, veh) for name in label if name != "none"}
    origin = (rng.uniform(-45.0, 55.0), rng.uniform(-120.0, 150.0), rng.uniform(0.0, 1200.0))
    noise_scale = rng.uniform(*NOISE_SCALE_RANGE)
    files = {}
    trips = []
    for k, ambient_c in enumerate(_ambients(rng, n_trips), start=1):
        duration_s = rng.uniform(*DURATION_RANGE_S)
        route = random_route(rng, duration_s * 22.0 + 3000.0, rng.uniform(0.15, 1.0))
        drv = draw_driver(rng)
        truth = Truth(veh, effects, ambient_c, POWER_CAP_W[cls])
        nominal = Truth(veh, {}, ambient_c, POWER_CAP_W[cls])
        rows, led = drive(route, truth, nominal, drv, rng, duration_s,
                          rng.uniform(1.0, 15.0), rng.uniform(2.0, 15.0))
        amb_logged = round(ambient_c, 1)
        lines = log_rows(rows, rng, origin, amb_logged, clean, noise_scale)
        files[f"trip_{k:02d}.csv"] = HEADER + "\n" + "\n".join(lines) + "\n"
        trips.append({
            "trip": k,
            "distance_m": led["distance_m"],
            "duration_s": round(led["duration_s"], 1),
            "energy_j": led["load"],
            "ambient_temp_c": ambient_c,
            "nominal_energy_j": led["nominal"],
            "aggressiveness": drv["aggressiveness"],
        })
    params = {}
    for p in effects.values():
        params.update(p)
    answer = {
        "effect": "+".join(effects) if effects else "none",
        "params": params,
        "trips": trips,
        "vehicle_class": cls,
        "logger_noise_scale": 0.0 if clean else noise_scale,
        "generator": {"version": VERSION, "seed": seed, "case": index, "clean": clean},
    }
    return veh, answer, files


def _write_case(job):
    seed, index, label, n_trips, clean, out = job
    t0 = time.time()
    veh, answer, files = make_case(seed, index, label, n_trips, clean)
    name = f"case_{index:03d}"
    case_dir = os.path.join(out, name)
    os.makedirs(case_dir, exist_ok=True)
    with open(os.path.join(case_dir, "vehicle.json"), "w") as f:
        json.dump(veh, f, indent=2)
        f.write("\n")
    for fname, text in files.items():
        with open(os.path.join(case_dir, fname), "w") as f:
            f.write(text)
    with open(os.path.join(out, "answers", name + ".json"), "w") as f:
        json.dump(answer, f, indent=2)
        f.write("\n")
    return name, answer["effect"], time.time() - t0


def _fraction(text):
    x = float(text)
    if not 0.0 <= x <= 1.0 or math.isnan(x):
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1], got {text!r}")
    return x


def _positive(text):
    x = int(text)
    if x < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return x


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=_positive, required=True, help="number of cases")
    ap.add_argument("--seed", type=int, required=True, help="seed of every random draw")
    ap.add_argument("--out", required=True, help="output folder (created)")
    ap.add_argument("--two-effect-fraction", type=_fraction, default=0.2,
                    help="fraction of cases with two hidden effects at once [default 0.2]")
    ap.add_argument("--trips", type=_positive, default=4, help="trips per case [default 4]")
    ap.add_argument("--jobs", type=_positive, default=min(2, os.cpu_count() or 1),
                    help="worker processes [default: up to 2]")
    ap.add_argument("--extra-effects", default="",
                    help="comma-separated effects drawn besides the eight of the development set "
                         f"(of: {', '.join(EXTRA_EFFECTS)}) [default: none]")
    ap.add_argument("--clean", action="store_true",
                    help="a perfect logger: no noise, rounding, dropouts, freezes or resets")
    args = ap.parse_args(argv)
    if os.path.exists(args.out) and os.listdir(args.out):
        ap.error(f"--out {args.out}: the folder exists and is not empty")
    extra = tuple(e for e in args.extra_effects.split(",") if e)
    unknown = [e for e in extra if e not in EXTRA_EFFECTS]
    if unknown:
        ap.error(f"--extra-effects: unknown {', '.join(unknown)}; expected any of "
                 f"{', '.join(EXTRA_EFFECTS)}")
    effect_pool = EFFECTS + extra
    os.makedirs(os.path.join(args.out, "answers"), exist_ok=True)
    labels = case_labels(random.Random(f"hidden-gen:{args.seed}:labels"), args.cases,
                         args.two_effect_fraction, effect_pool)
    jobs = [(args.seed, i + 1, lab, args.trips, args.clean, args.out)
            for i, lab in enumerate(labels)]
    t0 = time.time()
    if args.jobs > 1:
        with multiprocessing.Pool(args.jobs) as pool:
            done = list(pool.imap(_write_case, jobs))
    else:
        done = [_write_case(j) for j in jobs]
    with open(os.path.join(args.out, "README.md"), "w") as f:
        f.write(_readme(args, done))
    counts = {}
    for _, eff, _ in done:
        counts[eff] = counts.get(eff, 0) + 1
    print(f"wrote {len(done)} cases to {args.out} in {time.time() - t0:.1f} s")
    for eff in ("none",) + effect_pool:
        print(f"  {eff:12s} {counts.pop(eff, 0)}")
    print(f"  two effects  {sum(counts.values())}")
    return 0


def _readme(args, done):
    cmd = (f"python3 tools/hidden-gen/generate.py --cases {args.cases} --seed {args.seed} "
           f"--out {args.out} --two-effect-fraction {args.two_effect_fraction} "
           f"--trips {args.trips}" + (" --clean" if args.clean else "")
           + (f" --extra-effects {args.extra_effects}" if args.extra_effects else ""))
    lines = [
        "# Hidden-effect telemetry (independent generator)",
        "",
        f"Made by `{cmd}` ({VERSION}); the models, sensor faults and effect sizes are described",
        "in tools/hidden-gen/README.md of the ecotwin repository. Layout, columns and answer keys",
        "as in the hidden-effects development set (v2); `answers/case_NNN.json` also carries,",
        "per trip, `nominal_energy_j` (the nominal model on the same drive) and the driver's",
        "`aggressiveness`, plus the case's `vehicle_class` and `logger_noise_scale`.",
        "",
        f"{len(done)} cases; the answer keys are in `answers/` only.",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
