"""Side-by-side check of ecotwin's battery-ageing models against NREL BLAST-Lite.

Reads the one-day SoC/temperature profiles written by
`cargo run --release --example bus_day_profile` (one per policy) and our own results (the
example's JSON), runs BLAST-Lite's two LFP/graphite models on the same profiles repeated
daily (`simulate_battery_life(..., is_constant_input=True)`: stressors from the day, the state
advanced day by day), and prints a markdown table: years to 80 % capacity and the gain of the
gentle policy. Also compares the calendar models alone at rest (start SoC, 25 °C).

Usage (benches/blast_lite_check.sh does all of it):
    python benches/blast_lite_check.py DIR   # DIR holds bus-day-POLICY.csv and .json
"""

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from blast import models

BLAST = [
    ("BLAST-Lite LFP-Gr 250 Ah prismatic", models.Lfp_Gr_250AhPrismatic),
    ("BLAST-Lite LFP-Gr Sony/Murata 3 Ah 26650", models.Lfp_Gr_SonyMurata3Ah_Battery),
]
POLICIES = ["nominal", "gentle"]


def years_to(profile, cls, q_end=0.8, max_years=60.0):
    m = cls()
    m.simulate_battery_life(
        profile,
        threshold_capacity=q_end,
        threshold_time=max_years,
        is_constant_input=True,
    )
    t = np.asarray(m.stressors["t_days"], dtype=float)
    q = np.asarray(m.outputs["q"], dtype=float)
    if q[-1] > q_end:
        return float("inf"), m
    # linear interpolation of the crossing day
    i = int(np.argmax(q < q_end))
    f = (q[i - 1] - q_end) / (q[i - 1] - q[i])
    return (t[i - 1] + f * (t[i] - t[i - 1])) / 365.0, m


def main():
    d = Path(sys.argv[1])
    ours = {p: json.loads((d / f"bus-day-{p}.json").read_text()) for p in POLICIES}
    rows = {}
    for p in POLICIES:
        df = pd.read_csv(d / f"bus-day-{p}.csv")
        profile = {
            "Time_s": df.time_s.values,
            "SOC": df.soc.values,
            "Temperature_C": df.temperature_c.values,
        }
        for o in ours[p]["life_from_profile"]:
            name = f"ecotwin {o['cycle_model']} + swierczynski-2015"
            rows.setdefault(name, {})[p] = (o["years"], o["cycle_loss_pct"], o["calendar_loss_pct"])
        for name, cls in BLAST:
            y, m = years_to(profile, cls)
            # time-driven and throughput-driven parts (the Sony/Murata model splits the
            # throughput part into long-term fade and break-in)
            out = m.outputs
            q_t = sum(100 * (1 - out[k][-1]) for k in out if k.startswith("q_") and k.endswith("_t"))
            q_c = sum(100 * (1 - out[k][-1]) for k in out if k.startswith("q_") and k.endswith("EFC"))
            rows.setdefault(name, {})[p] = (y, q_c, q_t)
    print("| model | years to 80 % (nominal) | cycle / calendar loss at EOL (%) | years (gentle) | gentle gain |")
    print("|---|---|---|---|---|")
    for name, r in rows.items():
        yn, cn, tn = r["nominal"]
        yg, _, _ = r["gentle"]
        print(f"| {name} | {yn:.2f} | {cn:.1f} / {tn:.1f} | {yg:.2f} | {100 * (yg / yn - 1):+.1f} % |")
    # calendar alone: rest at the start SoC and 25 °C
    soc0 = ours["nominal"]["start_soc"]
    t = np.arange(0, 86400 + 1, 3600.0)
    rest = {"Time_s": t, "SOC": np.full_like(t, soc0), "Temperature_C": np.full_like(t, 25.0)}
    print()
    print(f"Calendar only, rest at SoC {soc0:.2f} and 25 °C: years to 80 %")
    print(f"- ecotwin swierczynski-2015: {ours['nominal']['calendar_only_years']:.2f}")
    for name, cls in BLAST:
        y, _ = years_to(rest, cls, max_years=100.0)
        print(f"- {name}: " + (f"{y:.2f}" if np.isfinite(y) else "more than 100"))
    print()
    print("Day: " + ", ".join(
        f"{p}: {ours[p]['trips_per_day']} trips of {ours[p]['trip_s']:.0f} s, "
        f"{ours[p]['day_equivalent_full_cycles']:.3f} EFC/day" for p in POLICIES))


if __name__ == "__main__":
    main()
