#!/usr/bin/env bash
# Scores `ecotwin diagnose` / `calibrate` (the repeated loop) on a hidden-effects data set.
#
#   scripts/score-hidden-effects.sh [DATA_DIR] [ECOTWIN]
#
# DATA_DIR defaults to ../shared/data/hidden-effects-dev-v2 (case_NN/ with vehicle.json and
# trip_KK.csv, answers/case_NN.json); sets written by tools/hidden-gen/generate.py have the same
# layout. For each case it runs the loop as a user would: diagnose, calibrate the top effect
# (default choice: the step is named by what calibrate fitted), diagnose the calibrated
# vehicle, ... until nothing is significant (at most 3
# steps), and prints the effects named at each step, the mean |trip energy error| after each
# step, the answer key and the fitted sizes against the answer. The answer keys are read only
# here, to score; nothing in the tool reads them.
#
# Sizes (answer-key parameter -> the tool's parameter, "within 25 %" = |fit/true - 1| <= 0.25):
#   wind        speed_mps                       -> speed_mps (from_deg compared as a compass
#                                                  bearing, reported, not scored)
#   aux         extra_w                         -> extra_w
#   heater      mean over the case's trips of w_per_k * max(0, setpoint_c - T)   (W)
#               -> mean of heat_w_per_k * max(0, 20 - T) + cool_w_per_k * max(0, T - 20)
#               (the tool's comfort temperature is fixed at 20 °C; w_per_k itself is printed too)
#   payload     (mass_factor - 1) * mass_kg     -> extra_mass_kg
#   cornering   1 / cornering_stiffness         -> drag_per_n   (drag = drag_per_n * (m v² κ)²)
#   crr_speed   crr / v_ref_mps                 -> crr_per_mps
#   regen_decel alpha                           -> alpha_mps2
#   battery_r   (r_factor - 1) * battery_resistance_ohm -> extra_ohm
#   regen_limit max_regen_w                     -> max_w  (generate.py --extra-effects)
# A single-effect case's size is the first step's fit when that step names the effect; a
# two-effect case's sizes are those of the last calibration (which refits all effects jointly).
#
# With SCORE_LOOP=explain in the environment, the loop is one `ecotwin explain --json` per case
# (its steps, stop rule and near-tie branch) instead of the repeated diagnose/calibrate.
set -euo pipefail
dir=${1:-../shared/data/hidden-effects-dev-v2}
bin=${2:-target/release/ecotwin}
[ -d "$dir" ] || { echo "score-hidden-effects: no data folder $dir" >&2; exit 2; }
[ -x "$bin" ] || { echo "score-hidden-effects: no ecotwin binary $bin" >&2; exit 2; }
exec python3 - "$dir" "$bin" <<'PY'
import glob, json, math, os, subprocess, sys, tempfile

data_dir, binary = sys.argv[1], sys.argv[2]
TOOL_NAME = {"battery_r": "battery_resistance"}
EFFECTS = ["none", "wind", "aux", "heater", "payload", "cornering", "crr_speed", "regen_decel",
           "regen_limit",
           "battery_resistance"]
TOL = 0.25


class ToolError(Exception):
    pass


def run(args):
    r = subprocess.run([binary] + args, capture_output=True, text=True)
    if r.returncode != 0:
        raise ToolError(f"`ecotwin {args[0]}` exited {r.returncode}: "
                        f"{r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ''}")
    return json.loads(r.stdout)


def sizes(effect, ans, veh, fit):
    """(true, fitted, label) of one effect; fit maps the tool's parameter names to values."""
    p = ans["params"]
    if effect == "wind":
        return p["speed_mps"], fit.get("speed_mps"), "m/s"
    if effect == "aux":
        return p["extra_w"], fit.get("extra_w"), "W"
    if effect == "heater":
        temps = [t["ambient_temp_c"] for t in ans["trips"]]
        true = sum(p["w_per_k"] * max(0.0, p["setpoint_c"] - t) for t in temps) / len(temps)
        if "heat_w_per_k" not in fit:
            return true, None, "W"
        got = sum(fit["heat_w_per_k"] * max(0.0, 20.0 - t)
                  + fit.get("cool_w_per_k", 0.0) * max(0.0, t - 20.0) for t in temps) / len(temps)
        return true, got, "W"
    if effect == "payload":
        return (p["mass_factor"] - 1.0) * veh["mass_kg"], fit.get("extra_mass_kg"), "kg"
    if effect == "cornering":
        return 1.0 / p["cornering_stiffness_n_per_rad"], fit.get("drag_per_n"), "1/N"
    if effect == "crr_speed":
        return veh["crr"] / p["v_ref_mps"], fit.get("crr_per_mps"), "s/m"
    if effect == "regen_decel":
        return p["alpha"], fit.get("alpha_mps2"), "m/s²"
    if effect == "battery_resistance":
        return ((p["r_factor"] - 1.0) * veh["battery_resistance_ohm"], fit.get("extra_ohm"), "Ω")
    if effect == "regen_limit":
        return p["max_regen_w"], fit.get("max_w"), "W"
    raise KeyError(effect)


def fits_of(cal, effect):
    return {f["parameter"]: f["value"] for f in cal["fitted"] if f["effect"] == effect}


def score_case(case_dir, tmp):
    name = os.path.basename(case_dir)
    ans = json.load(open(os.path.join(data_dir, "answers", name + ".json")))
    answer = [TOOL_NAME.get(e, e) for e in ans["effect"].split("+")]
    veh_file = os.path.join(case_dir, "vehicle.json")
    veh = json.load(open(veh_file))
    trips = sorted(glob.glob(os.path.join(case_dir, "trip_*.csv")))
    vehicle, named, errs, cals, error = veh_file, [], [], [], None
    try:
        if os.environ.get("SCORE_LOOP") == "explain":
            x = run(["explain", "--vehicle", vehicle, "--telemetry", *trips, "--max-steps", "3",
                     "--out", os.path.join(tmp, f"{name}-explained.toml"), "--json"])
            errs = [x["start_train"]["mean_abs_trip_error_pct"]]
            for s in x["steps"]:
                named.append(s["effect"])
                errs.append(s["train"]["mean_abs_trip_error_pct"])
                cals.append({"fitted": s["fitted"]})
        for step in (1, 2, 3) if os.environ.get("SCORE_LOOP") != "explain" else ():
            d = run(["diagnose", "--vehicle", vehicle, "--telemetry", *trips, "--json"])
            errs.append(d["baseline_mean_abs_trip_error_pct"])
            if not d["top"]:
                break
            out = os.path.join(tmp, f"{name}-{step}.toml")
            cal = run(["calibrate", "--vehicle", vehicle, "--telemetry", *trips,
                       "--out", out, "--json"])
            # the step is what calibrate's default choice fitted (it may weigh an energy
            # effect against a voltage-only pick of the diagnosis), else the diagnosis' top
            choice = cal.get("default_choice") or {}
            named.append(choice.get("effect") or d["top"])
            cals.append(cal)
            vehicle = out
    except ToolError as e:
        # scored as far as the loop got; the failure is printed with the case
        error = str(e)
        if len(cals) < len(named):
            named = named[:len(cals)]
    size = {}
    if answer != ["none"]:
        for e in answer:
            if e not in named:
                continue
            if len(answer) == 1:
                cal = cals[0] if named[0] == e else None
            else:
                cal = cals[-1]
            if cal is None:
                continue
            true, got, unit = sizes(e, ans, veh, fits_of(cal, e))
            if got is not None:
                size[e] = (true, got, unit)
            if e == "heater" and got is not None:
                size["heater_w_per_k"] = (ans["params"]["w_per_k"],
                                          fits_of(cal, e).get("heat_w_per_k"), "W/K")
            if e == "wind" and got is not None:
                b = (90.0 - math.degrees(ans["params"]["from_rad"])) % 360.0
                size["wind_from_deg"] = (b, fits_of(cal, e).get("from_deg"), "°")
    return {"case": name, "answer": answer, "named": named, "errs": errs, "size": size,
            "error": error}


def fmt_size(size):
    out = []
    for e, (true, got, unit) in size.items():
        if e == "wind_from_deg":
            err = (got - true + 180.0) % 360.0 - 180.0
            out.append(f"from {true:.0f}->{got:.0f}° ({err:+.0f}°)")
        elif e == "heater_w_per_k":
            out.append(f"{true:.0f}->{got:.0f} W/K")
        else:
            out.append(f"{e} {true:.3g}->{got:.3g} {unit} ({100.0 * (got / true - 1.0):+.0f}%)")
    return "; ".join(out)


def top1(r):
    """The first step's verdict; a tool failure before any verdict is never right."""
    if not r["errs"]:
        return "error"
    return r["named"][0] if r["named"] else "none"


def within(r, e):
    if e not in r["size"]:
        return False
    true, got, _ = r["size"][e]
    return abs(got / true - 1.0) <= TOL


cases = sorted(glob.glob(os.path.join(data_dir, "case_*")))
if not cases:
    sys.exit(f"score-hidden-effects: no case_* folders in {data_dir}")
res = []
with tempfile.TemporaryDirectory() as tmp:
    print(f"{'case':<9} {'answer':<24} {'named (step by step)':<36} "
          f"{'mean |trip error| % per step':<30} fitted size vs answer")
    for c in cases:
        r = score_case(c, tmp)
        res.append(r)
        got = "+".join(r["named"]) or ("none" if r["errs"] else "(tool error)")
        errs = " → ".join(f"{e:.2f}" for e in r["errs"])
        note = f"  [stopped: {r['error']}]" if r["error"] else ""
        print(f"{r['case']:<9} {'+'.join(r['answer']):<24} {got:<36} {errs:<30} "
              f"{fmt_size(r['size'])}{note}", flush=True)

n = len(res)
first_ok = sum(1 for r in res if top1(r) in r["answer"])
all_ok = sum(1 for r in res
             if not r["error"] and sorted(r["named"] or ["none"]) == sorted(r["answer"]))
print(f"first step names one of the hidden effects (or none): {first_ok} of {n}")
print(f"the loop names exactly the hidden effects:            {all_ok} of {n}")
failed = [r["case"] for r in res if r["error"]]
if failed:
    print(f"the tool failed (exit code ≠ 0) in {len(failed)} case(s): {', '.join(failed)}")

single = [r for r in res if len(r["answer"]) == 1]
print()
print(f"single-effect cases: top-1 right, fitted size within ±{100 * TOL:.0f} % of the answer")
print(f"{'effect':<20} {'cases':>5} {'top-1 right':>12} {'size within':>12}  named instead")
tot_n = tot_ok = tot_size = tot_sized = 0
for e in EFFECTS:
    rs = [r for r in single if r["answer"][0] == e]
    if not rs:
        continue
    ok = [r for r in rs if top1(r) == e]
    wrong = {}
    for r in rs:
        top = top1(r)
        if top != e:
            wrong[top] = wrong.get(top, 0) + 1
    sz = "—" if e == "none" else f"{sum(1 for r in rs if within(r, e))}/{len(rs)}"
    tot_n += len(rs)
    tot_ok += len(ok)
    if e != "none":
        tot_size += sum(1 for r in rs if within(r, e))
        tot_sized += len(rs)
    others = ", ".join(f"{k} ×{v}" for k, v in sorted(wrong.items(), key=lambda kv: -kv[1]))
    print(f"{e:<20} {len(rs):>5} {len(ok):>8}/{len(rs):<3} {sz:>12}  {others}")
if tot_n:
    print(f"{'all single':<20} {tot_n:>5} {tot_ok:>8}/{tot_n:<3} {f'{tot_size}/{tot_sized}':>12}"
          f"  top-1 {100.0 * tot_ok / tot_n:.1f} %")
two = [r for r in res if len(r["answer"]) == 2]
if two:
    both = [r for r in two if all(e in r["named"] for e in r["answer"])]
    exact = [r for r in two if not r["error"] and sorted(r["named"]) == sorted(r["answer"])]
    sized = [r for r in both if all(within(r, e) for e in r["answer"])]
    print()
    print(f"two-effect cases: {len(two)}; both named {len(both)} ({100.0 * len(both) / len(two):.0f} %),"
          f" exactly these two {len(exact)}, both named and both sizes within ±{100 * TOL:.0f} %"
          f" {len(sized)} ({100.0 * len(sized) / len(two):.0f} %)")
PY
