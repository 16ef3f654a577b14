"""What a case is made of: the nominal vehicle, the hidden effects and their sizes.

Vehicle classes (ranges of the nominal ``vehicle.json`` the model is told; the truth uses the
same values plus the hidden effects):

| class | mass kg | CdA m² | C_rr | η_drive | η_regen | aux W | OCV V | R Ω |
|---|---|---|---|---|---|---|---|---|
| v2 minibus (3 cases in 5) | 2600 | 2.1 | 0.0095 | 0.88 | 0.65 | 300 | 350 | 0.08 |
| minibus | 2300-3800 | 1.9-2.8 | 0.008-0.011 | 0.85-0.91 | 0.60-0.72 | 250-600 | 330-400 | 0.05-0.10 |
| van | 1900-2800 | 0.8-1.4 | 0.008-0.010 | 0.86-0.92 | 0.60-0.72 | 200-450 | 350-400 | 0.05-0.09 |
| car | 1300-2200 | 0.50-0.75 | 0.007-0.010 | 0.86-0.93 | 0.60-0.75 | 150-400 | 350-400 or 700-800 | 0.05-0.09 (×2 at 800 V) |

Effects (names and answer-key parameters as in the development set's README):

| effect | parameter | range |
|---|---|---|
| wind | speed_mps, from_rad | 3-8 m/s, from any direction |
| aux | extra_w | 500-3000 W |
| heater | w_per_k, setpoint_c | 30-120 W/K, 18-22 °C |
| payload | mass_factor | 1.10-1.40 (3 in 4 cases) or 0.85-0.95 |
| cornering | cornering_stiffness_n_per_rad | C_α = c · m · g, c = 1.8-5 /rad (log-uniform) |
| crr_speed | v_ref_mps | 10-40 m/s |
| regen_decel | alpha | 0.2-0.6 m/s² |
| battery_r | r_factor | 1.5-3.0 |

Extra effects, drawn only when named with `--extra-effects` (so that the sets of the commands
above stay as they were):

| effect | parameter | range |
|---|---|---|
| regen_limit | max_regen_w (largest regenerated battery power) | 4-10 W per kg of the vehicle's mass |
"""

import math

EFFECTS = ("wind", "aux", "heater", "payload", "cornering", "crr_speed", "regen_decel",
           "battery_r")
# effects drawn only when asked for (`generate.py --extra-effects`)
EXTRA_EFFECTS = ("regen_limit",)

V2_MINIBUS = {
    "name": "minibus-ev",
    "mass_kg": 2600.0,
    "rotating_mass_factor": 0.05,
    "cda_m2": 2.1,
    "crr": 0.0095,
    "drive_efficiency": 0.88,
    "regen_efficiency": 0.65,
    "aux_power_w": 300.0,
    "battery_ocv_v": 350.0,
    "battery_resistance_ohm": 0.08,
    "battery_capacity_ah": 120.0,
}

# class -> field -> (low, high); rounded to the digits in ROUND
CLASSES = {
    "minibus": {"mass_kg": (2300, 3800), "rotating_mass_factor": (0.04, 0.07),
                "cda_m2": (1.9, 2.8), "crr": (0.008, 0.011), "drive_efficiency": (0.85, 0.91),
                "regen_efficiency": (0.60, 0.72), "aux_power_w": (250, 600),
                "battery_ocv_v": (330, 400), "battery_resistance_ohm": (0.05, 0.10),
                "battery_capacity_ah": (100, 200)},
    "van": {"mass_kg": (1900, 2800), "rotating_mass_factor": (0.04, 0.06),
            "cda_m2": (0.8, 1.4), "crr": (0.008, 0.010), "drive_efficiency": (0.86, 0.92),
            "regen_efficiency": (0.60, 0.72), "aux_power_w": (200, 450),
            "battery_ocv_v": (350, 400), "battery_resistance_ohm": (0.05, 0.09),
            "battery_capacity_ah": (150, 250)},
    "car": {"mass_kg": (1300, 2200), "rotating_mass_factor": (0.03, 0.05),
            "cda_m2": (0.50, 0.75), "crr": (0.007, 0.010), "drive_efficiency": (0.86, 0.93),
            "regen_efficiency": (0.60, 0.75), "aux_power_w": (150, 400),
            "battery_ocv_v": (350, 400), "battery_resistance_ohm": (0.05, 0.09),
            "battery_capacity_ah": (150, 230)},
}
ROUND = {"mass_kg": 0, "rotating_mass_factor": 3, "cda_m2": 2, "crr": 4, "drive_efficiency": 3,
         "regen_efficiency": 3, "aux_power_w": 0, "battery_ocv_v": 0,
         "battery_resistance_ohm": 3, "battery_capacity_ah": 0}
# wheel-power ceiling the driver (and the motor controller) keeps to [W]
POWER_CAP_W = {"minibus": 110e3, "van": 100e3, "car": 110e3}


def draw_vehicle(rng):
    """The nominal vehicle of one case: (class name, vehicle dict)."""
    if rng.random() < 0.6:
        return "minibus", dict(V2_MINIBUS)
    cls = rng.choice(tuple(CLASSES))
    veh = {"name": f"{cls}-ev"}
    for key, (lo, hi) in CLASSES[cls].items():
        veh[key] = round(rng.uniform(lo, hi), ROUND[key])
    if cls == "car" and rng.random() < 0.3:
        # an 800 V architecture: twice the cells in series, half the capacity in Ah
        veh["battery_ocv_v"] = round(2.0 * veh["battery_ocv_v"])
        veh["battery_resistance_ohm"] = round(2.0 * veh["battery_resistance_ohm"], 3)
        veh["battery_capacity_ah"] = round(0.5 * veh["battery_capacity_ah"])
    return cls, {k: float(v) if k != "name" else v for k, v in veh.items()}


def draw_effect(rng, name, veh):
    """Answer-key parameters of one hidden effect, sized for this vehicle."""
    if name == "wind":
        return {"speed_mps": rng.uniform(3.0, 8.0), "from_rad": rng.uniform(0.0, 2.0 * math.pi)}
    if name == "aux":
        return {"extra_w": rng.uniform(500.0, 3000.0)}
    if name == "heater":
        return {"w_per_k": rng.uniform(30.0, 120.0), "setpoint_c": rng.uniform(18.0, 22.0)}
    if name == "payload":
        if rng.random() < 0.75:
            return {"mass_factor": rng.uniform(1.10, 1.40)}
        return {"mass_factor": rng.uniform(0.85, 0.95)}
    if name == "cornering":
        c = math.exp(rng.uniform(math.log(1.8), math.log(5.0)))
        return {"cornering_stiffness_n_per_rad": c * veh["mass_kg"] * 9.81}
    if name == "crr_speed":
        return {"v_ref_mps": rng.uniform(10.0, 40.0)}
    if name == "regen_decel":
        return {"alpha": rng.uniform(0.2, 0.6)}
    if name == "battery_r":
        return {"r_factor": rng.uniform(1.5, 3.0)}
    if name == "regen_limit":
        return {"max_regen_w": rng.uniform(4.0, 10.0) * veh["mass_kg"]}
    raise ValueError(f"unknown effect {name!r}; expected one of "
                     f"{', '.join(EFFECTS + EXTRA_EFFECTS)}")


def case_labels(rng, n_cases, two_fraction, effects=EFFECTS):
    """Effect labels of the cases: singles (and "none") equally often, then pairs; shuffled.
    `effects` is the pool (EFFECTS, plus any extra ones asked for)."""
    n_two = int(round(two_fraction * n_cases))
    singles = ("none",) + tuple(effects)
    order = list(singles)
    rng.shuffle(order)
    labels = [(order[k % len(order)],) for k in range(n_cases - n_two)]
    pairs = [(a, b) for i, a in enumerate(effects) for b in effects[i + 1:]]
    rng.shuffle(pairs)
    labels += [tuple(rng.sample(pairs[k % len(pairs)], 2)) for k in range(n_two)]
    rng.shuffle(labels)
    return labels
