"""One trip: a human-like driver on a route, the true vehicle physics, 1 Hz logger means.

Truth physics, integrated at DT_S = 0.1 s (10 Hz). Over a step the acceleration a is constant,
v1 = v0 + a·dt, s1 = s0 + (v0 + v1)/2·dt, and every force is taken at the step's mean speed
v̄ = (v0 + v1)/2 and mid-position, so Σ m_eff·a·v̄·dt equals the change of ½·m_eff·v² exactly.

    F = ½ ρ C_dA (v̄ + w_h)|v̄ + w_h|            aero, w_h = w cos(φ_from − ψ) the head wind
      + m g C_rr (1 + v̄ / v_ref) cos θ          rolling (while moving), v_ref = ∞ unless crr_speed
      + m g sin θ                              grade
      + m (1 + k_rot) a                        inertia, rotating parts as a mass factor
      + (m v̄² κ)² / C_α                       cornering drag (tyre slip), C_α = ∞ unless cornering
    P_wheel = F v̄
    P_load  = P_wheel / η_drive                 if P_wheel > 0
            = P_wheel · η_regen                 if P_wheel ≤ 0; η_regen = exp(−α/|a|) (regen_decel)
            + P_aux + extra_w + w_per_k · max(0, T_set − T_amb)
    battery: OCV behind R, the terminal power is the load power,
             I = (OCV − √(OCV² − 4 R P_load)) / (2R),  V = OCV − R I

with ρ = 1.2 kg/m³, g = 9.81 m/s², m = mass_factor · m_nominal. The wind model is the
quasi-steady head-wind component (crosswind yaw effects on C_d ignored); the cornering drag is the
slip power of a linear tyre, F_y α = F_y²/C_α with F_y = m v² κ (Pacejka, "Tire and Vehicle
Dynamics", 3rd ed. 2012, §1.2-§3.2; Wong, "Theory of Ground Vehicles", 4th ed. 2008, §1.4);
speed-dependent rolling resistance as in Wong §1.2.2 (C_rr rising with speed);
regen_decel follows the VT-CPEM regenerative-braking efficiency η = exp(−α/|a|)
(Fiori et al., Applied Energy 168 (2016) 257-268).

Driver: a speed profile from the limits (times a per-trip speed factor with slow noise), curve
speeds √(a_lat/|κ|) and caps, passed backward with a comfortable deceleration; the driver looks
t_look ahead on it, tracks with a proportional gain, stops at stops with a just-sufficient
deceleration v²/2d, slows for random traffic (a slower vehicle ahead), and changes acceleration
with a bounded jerk (human-driving ranges: Bosetti, Da Lio & Saroldi, Eur. Transp. Res. Rev. 6
(2014) 157-170; comfort a_lat ≲ 2-3 m/s², jerk ~ 0.5-2 m/s³).
"""

import math

from route import DS_M, Stop

DT_S = 0.1


STEPS_PER_S = 10
RHO = 1.2
G = 9.81


class PackLimit(Exception):
    """A drawn case asks more power than its battery can deliver; the case is drawn again."""


def _interp(arr, s):
    i = int(s / DS_M)
    if i >= len(arr) - 1:
        return arr[-1]
    f = s / DS_M - i
    return arr[i] + f * (arr[i + 1] - arr[i])


def draw_driver(rng):
    """Per-trip driver parameters: one aggressiveness g ∈ [0, 1] plus individual spread."""
    g = rng.random()
    return {
        "aggressiveness": g,
        "a_max_mps2": 0.8 + 1.2 * g + rng.uniform(-0.1, 0.1),
        "b_comf_mps2": 0.7 + 1.2 * g + rng.uniform(-0.1, 0.1),
        "b_max_mps2": 3.5,
        "jerk_mps3": 0.5 + 1.5 * g + rng.uniform(-0.1, 0.1),
        "a_lat_mps2": 1.4 + 1.4 * g,
        "speed_factor": 0.92 + 0.12 * g + rng.uniform(-0.03, 0.03),
        "speed_noise": 0.03,
        "speed_noise_tau_s": rng.uniform(10.0, 40.0),
        "kp_per_s": 0.35 + 0.5 * g,
        "t_look_s": rng.uniform(0.8, 2.0),
        "traffic_per_s": rng.uniform(1.0 / 200.0, 1.0 / 60.0),
    }


def speed_profile(route, drv):
    """The speed the driver is willing to go at each grid point, passed backward with b_comf."""
    n = len(route.kappa)
    a_lat = drv["a_lat_mps2"]
    f = drv["speed_factor"]
    v = [0.0] * n
    for i in range(n):
        k = abs(route.kappa[i])
        vc = math.sqrt(a_lat / k) if k > 1e-6 else 1e9
        v[i] = min(route.vlim_mps[i] * f, vc, route.vcap_mps[i])
    v[-1] = 0.0
    two_b_ds = 2.0 * drv["b_comf_mps2"] * DS_M
    for i in range(n - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] * v[i + 1] + two_b_ds))
    return v


class Truth:
    """True vehicle = nominal vehicle dict + hidden effects (answer-key params)."""

    def __init__(self, veh, effects, ambient_c, power_cap_w):
        p = {}
        for e in effects.values():
            p.update(e)
        self.m_kg = veh["mass_kg"] * p.get("mass_factor", 1.0)
        self.m_eff_kg = self.m_kg * (1.0 + veh["rotating_mass_factor"])
        self.cda_m2 = veh["cda_m2"]
        self.crr = veh["crr"]
        self.inv_vref = 1.0 / p["v_ref_mps"] if "crr_speed" in effects else 0.0
        self.inv_calpha = (1.0 / p["cornering_stiffness_n_per_rad"]
                           if "cornering" in effects else 0.0)
        self.eta_d = veh["drive_efficiency"]
        self.eta_r = veh["regen_efficiency"]
        self.alpha = p["alpha"] if "regen_decel" in effects else None
        # regen_limit: the drive returns at most this battery power; the brakes take the rest
        self.regen_cap_w = p["max_regen_w"] if "regen_limit" in effects else math.inf
        heater = 0.0
        if "heater" in effects:
            heater = p["w_per_k"] * max(0.0, p["setpoint_c"] - ambient_c)
        self.load_w = veh["aux_power_w"] + p.get("extra_w", 0.0) + heater
        self.ocv_v = veh["battery_ocv_v"]
        self.r_ohm = veh["battery_resistance_ohm"] * p.get("r_factor", 1.0)
        self.wind_mps = p["speed_mps"] if "wind" in effects else 0.0
        self.wind_from_rad = p.get("from_rad", 0.0)
        # the controller's wheel-power ceiling, at most a third of the pack's matched-load power
        self.power_cap_w = min(power_cap_w, self.eta_d * self.ocv_v ** 2 / (4.0 * self.r_ohm) / 3.0)


def drive(route, truth, nominal, drv, rng, duration_s, idle_start_s, idle_end_s):
    """Drive one trip; returns (rows, ledger). A row is the mean over one logger second:
    (v, P_load, I, V, x, y, z, cos ψ, sin ψ, moving fraction). One long loop on purpose: it is
    the generator's hot path (about 40 000 steps a case), and locals keep it fast in CPython."""
    s = 0.0
    v = 0.0
    a = 0.0
    t_step = 0
    prof = speed_profile(route, drv)
    stops = list(route.stops)
    end_stop_set = False
    pending = 0
    dwell_left = idle_start_s
    dwelling = True
    event_cap, event_until, event_b = 1e9, -1.0, 0.0
    noise = 0.0
    ou_decay = math.exp(-1.0 / drv["speed_noise_tau_s"])
    ou_kick = drv["speed_noise"] * math.sqrt(1.0 - ou_decay * ou_decay)
    a_max, b_comf, b_max = drv["a_max_mps2"], drv["b_comf_mps2"], drv["b_max_mps2"]
    jerk_dt = drv["jerk_mps3"] * DT_S
    kp, t_look = drv["kp_per_s"], drv["t_look_s"]
    traffic_p = drv["traffic_per_s"] * DT_S
    finish_after_dwell = False
    # truth parameters as locals (the loop is the generator's hot path)
    tm, tme, tcda, tcrr = truth.m_kg, truth.m_eff_kg, truth.cda_m2, truth.crr
    tivr, tica, tetad, tetar, talpha = (truth.inv_vref, truth.inv_calpha, truth.eta_d,
                                        truth.eta_r, truth.alpha)
    tload, ocv, rr = truth.load_w, truth.ocv_v, truth.r_ohm
    wind, wfrom = truth.wind_mps, truth.wind_from_rad
    pcap = truth.power_cap_w
    rcap = truth.regen_cap_w
    nm, nme, ncda, ncrr = nominal.m_kg, nominal.m_eff_kg, nominal.cda_m2, nominal.crr
    netad, netar, nload = nominal.eta_d, nominal.eta_r, nominal.load_w
    kap, sgr, psis, xs, ys, zs = (route.kappa, route.sin_grade, route.psi_rad, route.x_m,
                                  route.y_m, route.z_m)
    n_grid = len(kap) - 2
    e_wheel = e_aero = e_roll = e_corner = e_grade = e_inertia = e_load = 0.0
    e_int = e_chem = e_nom = e_dloss = e_rloss = 0.0
    rows = []
    acc = [0.0] * 10
    f_res = 0.0
    while True:
        # ---- driver ----
        if dwelling:
            a_new = 0.0
            dwell_left -= DT_S
            if dwell_left <= 0.0:
                if finish_after_dwell:
                    break
                dwelling = False
        else:
            if not end_stop_set and t_step * DT_S >= duration_s - idle_end_s - 20.0:
                s_f = min(s + v * v / (1.4 * b_comf) + rng.uniform(30.0, 120.0),
                          n_grid * DS_M - 5.0)
                stops = stops[:pending] + [st for st in stops[pending:] if st.s_m < s_f - 20.0]
                stops.append(Stop(s_f, idle_end_s, "end"))
                end_stop_set = True
            s_stop = stops[pending].s_m if pending < len(stops) else n_grid * DS_M - 5.0
            d = s_stop - s
            v_t = _interp(prof, min(s + v * t_look, n_grid * DS_M)) * (1.0 + noise)
            v_t = min(v_t, math.sqrt(2.0 * b_comf * max(d - 1.0, 0.0)))
            if t_step * DT_S < event_until:
                v_t = min(v_t, event_cap)
            elif v > 5.0 and d > 150.0 and rng.random() < traffic_p:
                event_cap = v * rng.uniform(0.35, 0.85)
                event_until = t_step * DT_S + rng.uniform(5.0, 30.0)
                event_b = rng.uniform(0.3, 1.0)
            a_des = kp * (v_t - v)
            if t_step * DT_S < event_until:
                a_des = max(a_des, -event_b)
            a_top = a_max * max(0.3, 1.0 - v / 30.0)
            if v > 0.5:
                a_top = min(a_top, (pcap / v - f_res) / tme)
            a_des = min(a_des, a_top)
            jerk = jerk_dt
            if d > 0.0:
                a_need = v * v / (2.0 * max(d - 0.5, 0.1))
                if a_need > 0.5 * b_comf:
                    a_des = min(a_des, -1.05 * a_need)
                    jerk = max(jerk_dt, 3.0 * DT_S)
                elif d < 6.0 and v < 1.5:
                    # the last metre: brake to a standstill rather than creep towards the line
                    a_des = min(a_des, -0.6)
                    jerk = max(jerk_dt, 3.0 * DT_S)
            else:
                a_des = -b_max
                jerk = 10.0 * DT_S
            a_des = max(a_des, -b_max)
            a_new = a + max(-jerk, min(jerk, a_des - a))
        a = a_new
        v1 = v + a * DT_S
        if v1 < 0.0 or (dwelling and v == 0.0):
            v1 = 0.0
            a = -v / DT_S
        vm = 0.5 * (v + v1)
        sm = s + 0.5 * vm * DT_S
        # ---- truth physics at the step's mean speed and mid-position ----
        i = int(sm)
        fr = sm - i
        k = kap[i] + fr * (kap[i + 1] - kap[i])
        sg = sgr[i] + fr * (sgr[i + 1] - sgr[i])
        psi = psis[i] + fr * (psis[i + 1] - psis[i])
        cg = math.sqrt(1.0 - sg * sg)
        va = vm + wind * math.cos(wfrom - psi) if wind else vm
        f_aero = 0.5 * RHO * tcda * va * abs(va)
        f_roll = tm * G * tcrr * (1.0 + vm * tivr) * cg if vm > 0.0 else 0.0
        f_grade = tm * G * sg
        f_in = tme * a
        lat = tm * vm * vm * k
        f_cor = lat * lat * tica
        f_res = f_aero + f_roll + f_grade + f_cor
        p_w = (f_res + f_in) * vm
        if p_w > 0.0:
            p_l = p_w / tetad
            e_dloss += (p_l - p_w) * DT_S
        else:
            eta = (math.exp(-talpha / abs(a)) if a != 0.0 else 0.0) if talpha is not None else tetar
            p_l = max(p_w * eta, -rcap)
            e_rloss += (p_l - p_w) * DT_S
        p_l += tload
        disc = ocv * ocv - 4.0 * rr * p_l
        if disc < 0.0:
            # the load is more than the pack can deliver (OCV²/4R): no such drive exists
            raise PackLimit(f"load {p_l:.0f} W above the pack's {ocv * ocv / (4.0 * rr):.0f} W")
        cur = (ocv - math.sqrt(disc)) / (2.0 * rr)
        volt = ocv - rr * cur
        # the nominal model on the same drive (for the answer key's effect share)
        pn = (0.5 * RHO * ncda * vm * vm + (nm * G * ncrr * cg if vm > 0.0 else 0.0)
              + nm * G * sg + nme * a) * vm
        pn = (pn / netad if pn > 0.0 else pn * netar) + nload
        e_wheel += p_w * DT_S
        e_aero += f_aero * vm * DT_S
        e_roll += f_roll * vm * DT_S
        e_corner += f_cor * vm * DT_S
        e_grade += f_grade * vm * DT_S
        e_inertia += f_in * vm * DT_S
        e_load += p_l * DT_S
        e_int += rr * cur * cur * DT_S
        e_chem += ocv * cur * DT_S
        e_nom += pn * DT_S
        # ---- 1 Hz logger means ----
        acc[0] += vm
        acc[1] += p_l
        acc[2] += cur
        acc[3] += volt
        acc[4] += xs[i] + fr * (xs[i + 1] - xs[i])
        acc[5] += ys[i] + fr * (ys[i + 1] - ys[i])
        acc[6] += zs[i] + fr * (zs[i + 1] - zs[i])
        acc[7] += math.cos(psi)
        acc[8] += math.sin(psi)
        acc[9] += 1.0 if vm > 0.0 else 0.0
        s += vm * DT_S
        v = v1
        t_step += 1
        if t_step % STEPS_PER_S == 0:
            rows.append(tuple(x / STEPS_PER_S for x in acc))
            acc = [0.0] * 10
            noise = noise * ou_decay + ou_kick * rng.gauss(0.0, 1.0)
        # ---- arrival at a stop ----
        if not dwelling and v == 0.0 and t_step > 1:
            s_stop = stops[pending].s_m if pending < len(stops) else n_grid * DS_M - 5.0
            if s_stop - s < 6.0:
                dwelling = True
                if pending < len(stops):
                    dwell_left = stops[pending].dwell_s
                    finish_after_dwell = stops[pending].kind == "end"
                else:
                    dwell_left, finish_after_dwell = idle_end_s, True
                pending += 1
        if t_step > 3 * STEPS_PER_S * duration_s:
            raise RuntimeError(f"the trip did not end: t = {t_step * DT_S:.1f} s, s = {s:.1f} m, "
                               f"v = {v:.3g} m/s, stop {pending} of {len(stops)}")
        if s >= n_grid * DS_M - 1.0:
            raise RuntimeError("the driver ran off the end of the route")
    e_kin = 0.5 * tme * v * v
    e_pot = tm * G * (_interp(zs, s) - zs[0])
    # the trip's energy ledger [J]: every term integrated once, plus the end state
    led = dict(wheel=e_wheel, aero=e_aero, roll=e_roll, corner=e_corner, grade=e_grade,
               inertia=e_inertia, load=e_load, internal=e_int, chemical=e_chem, nominal=e_nom,
               drive_loss=e_dloss, regen_loss=e_rloss, kinetic_end=e_kin, potential_end=e_pot,
               aux=tload * t_step * DT_S, distance_m=s, duration_s=t_step * DT_S)
    return rows, led
