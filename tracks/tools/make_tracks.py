#!/usr/bin/env python3
"""Regenerate ecotwin's shipped tracks (python3 standard library only).

Run from the repository root:

    python3 tracks/tools/make_tracks.py            # write tracks/, then check them
    python3 tracks/tools/make_tracks.py --check    # only check what is in tracks/

What it does:
  * sem-london-2017, sem-london-2018: copied from ../shared/data/tracks/sem_london_201X.csv
    (override with --shared DIR) when that folder is present; only the column order changes.
    If a loop does not close, one closing point (a copy of the first point) is appended and
    lap_length_m is set to the new last distance. If the folder is absent, the copies already
    in tracks/ are left as they are.
  * brooklands-like, flat-oval, hilly-test: synthetic, built here from straights, circular arcs
    and clothoid (linear-curvature) transitions, closed exactly by solving for three straight
    lengths, and sampled every 1 m of arc length.
  * Every track is then checked: distance strictly increasing from 0, last distance equal to
    lap_length_m, loop closure within 1 m, elevation equal at both ends, and a summary
    (elevation range, climb per lap after a 20 m moving-window elevation smoothing, largest
    smoothed grade, tightest radius after 10 m curvature smoothing) is printed as a Markdown table.

Output is deterministic: rerunning it gives byte-identical files.
"""

import argparse
import csv
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
TRACKS = os.path.dirname(HERE)
ROOT = os.path.dirname(TRACKS)
DEFAULT_SHARED = os.path.normpath(os.path.join(ROOT, "..", "shared", "data", "tracks"))

HEADER = "distance_m,elevation_m,x_m,y_m"
MIN_AVG_KMH = 25.0
GRADE_SMOOTHING_M = 20.0
CURVATURE_SMOOTHING_M = 10.0

LONDON_SOURCE = (
    "FuelFighter/Car_Simulation on GitHub (NTNU Shell Eco-marathon team simulation), file {f}; "
    "no licence stated; factual measurements of a public circuit. Copied from "
    "shared/data/tracks/{c} with only the column order changed{extra}."
)


# --------------------------------------------------------------------------- formatting

def fmt(v, decimals=3):
    s = "%.*f" % (decimals, v)
    if s.startswith("-") and float(s) == 0.0:
        s = s[1:]
    return s


def write_csv(path, rows):
    """rows: list of (distance, elevation, x, y) as strings or floats."""
    with open(path, "w", newline="\n") as f:
        f.write(HEADER + "\n")
        for r in rows:
            f.write(",".join(c if isinstance(c, str) else fmt(c) for c in r) + "\n")


def toml_str(s):
    assert '"' not in s and "\\" not in s and "\n" not in s, s
    return '"' + s + '"'


def write_toml(path, meta):
    lines = [
        "name = %s" % toml_str(meta["name"]),
        "description = %s" % toml_str(meta["description"]),
        "source = %s" % toml_str(meta["source"]),
        "profile_csv = %s" % toml_str(meta["name"] + ".csv"),
        "closed_loop = true",
        "lap_length_m = %s" % fmt(meta["lap_length_m"]),
        "laps = %d" % meta.get("laps", 1),
        "min_average_speed_kmh = %.1f" % MIN_AVG_KMH,
        "standing_start = true",
        "final_stop = true",
        "grade_smoothing_m = %.1f" % GRADE_SMOOTHING_M,
        "curvature_smoothing_m = %.1f" % CURVATURE_SMOOTHING_M,
    ]
    with open(path, "w", newline="\n") as f:
        f.write("\n".join(lines) + "\n")


# --------------------------------------------------------------------------- real tracks

def copy_london(shared, src_name, name, xlsx_name, description):
    src = os.path.join(shared, src_name)
    if not os.path.exists(src):
        print("note: %s not found; keeping tracks/%s.csv as it is" % (src, name))
        return False
    with open(src, newline="") as f:
        rd = csv.DictReader(f)
        rows = [(r["distance_m"], r["elevation_m"], r["x_m"], r["y_m"]) for r in rd]
    first, last = rows[0], rows[-1]
    gap = math.hypot(float(last[2]) - float(first[2]), float(last[3]) - float(first[3]))
    extra = ""
    if gap > 1e-3:
        # The loop does not close: append a copy of the first point, one gap further on.
        d_close = float(last[0]) + gap
        rows.append((fmt(d_close), first[1], first[2], first[3]))
        extra = ("; the source loop ends %.3f m short of its first point, so one closing point "
                 "(a copy of the first) was appended at %s m" % (gap, fmt(d_close)))
    if float(rows[-1][1]) != float(first[1]):
        print("warning: %s elevation differs at the two ends of the lap" % name)
    lap = float(rows[-1][0])
    write_csv(os.path.join(TRACKS, name + ".csv"), rows)
    write_toml(os.path.join(TRACKS, name + ".toml"), {
        "name": name,
        "description": description,
        "source": LONDON_SOURCE.format(f=xlsx_name, c=src_name, extra=extra),
        "lap_length_m": lap,
    })
    return True


# --------------------------------------------------------------------------- synthetic geometry

def turn(angle_deg, radius, ramp):
    """A turn of angle_deg (positive = left) at constant radius, entered and left through
    clothoid ramps of length `ramp` (curvature changes linearly between 0 and 1/radius).
    Returns pieces (length, k_start, k_end)."""
    k = math.copysign(1.0 / radius, angle_deg)
    theta = math.radians(abs(angle_deg))
    arc = theta * radius - ramp          # each ramp turns k*ramp/2, the two together k*ramp
    if arc < -1e-9:
        raise ValueError("ramp too long for turn %r" % ((angle_deg, radius, ramp),))
    pieces = []
    if ramp > 0:
        pieces.append((ramp, 0.0, k))
    if arc > 1e-9:
        pieces.append((arc, k, k))
    if ramp > 0:
        pieces.append((ramp, k, 0.0))
    return pieces


def heading_in_piece(h0, L, k0, k1, t):
    return h0 + k0 * t + (k1 - k0) * t * t / (2.0 * L)


def advance(state, piece, t0, t1, step=0.02):
    """Integrate position from local t0 to t1 inside a piece (composite Simpson)."""
    x, y, h0 = state       # h0: heading at the start of the piece
    L, k0, k1 = piece
    if t1 <= t0:
        return x, y
    if k0 == 0.0 and k1 == 0.0:
        return x + (t1 - t0) * math.cos(h0), y + (t1 - t0) * math.sin(h0)
    n = max(2, int(math.ceil((t1 - t0) / step)))
    if n % 2:
        n += 1
    hstep = (t1 - t0) / n
    sx = sy = 0.0
    for i in range(n + 1):
        w = 1 if i in (0, n) else (4 if i % 2 else 2)
        h = heading_in_piece(h0, L, k0, k1, t0 + i * hstep)
        sx += w * math.cos(h)
        sy += w * math.sin(h)
    return x + sx * hstep / 3.0, y + sy * hstep / 3.0


def pieces_of(segments, free_lengths):
    """segments: ('S', length or None for a free straight) or ('T', angle_deg, radius, ramp)."""
    out = []
    fi = 0
    for seg in segments:
        if seg[0] == "S":
            L = seg[1]
            if L is None:
                L = free_lengths[fi]
                fi += 1
            if L > 0:
                out.append((L, 0.0, 0.0))
        else:
            out.extend(turn(*seg[1:]))
    return out


def end_state(pieces):
    x = y = h = 0.0
    for p in pieces:
        x, y = advance((x, y, h), p, 0.0, p[0])
        L, k0, k1 = p
        h = heading_in_piece(h, L, k0, k1, L)
    return x, y, h


def solve3(a, b):
    """Solve the 3x3 system a @ v = b (Cramer's rule)."""
    def det(m):
        return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    d = det(a)
    if abs(d) < 1e-9:
        raise ValueError("closure system is singular")
    out = []
    for c in range(3):
        m = [row[:] for row in a]
        for r in range(3):
            m[r][c] = b[r]
        out.append(det(m) / d)
    return out


def close_loop(segments, target_length):
    """Choose the three free straights so that the lap ends at its start point and has
    the target length. Headings are set by the turns alone, so this is linear."""
    nfree = sum(1 for s in segments if s[0] == "S" and s[1] is None)
    assert nfree == 3, "need exactly three free straights"
    base = pieces_of(segments, [0.0, 0.0, 0.0])
    x0, y0, h_end = end_state(base)
    if abs(abs(h_end) - 2 * math.pi) > 1e-9:
        raise ValueError("turns must add up to +-360 degrees, got %.3f" % math.degrees(h_end))
    fixed = sum(p[0] for p in base)
    # heading at each free straight
    heads = []
    h = 0.0
    fi = 0
    for seg in segments:
        if seg[0] == "S":
            if seg[1] is None:
                heads.append(h)
        else:
            for L, k0, k1 in turn(*seg[1:]):
                h = heading_in_piece(h, L, k0, k1, L)
    a = [[math.cos(t) for t in heads], [math.sin(t) for t in heads], [1.0, 1.0, 1.0]]
    free = solve3(a, [-x0, -y0, target_length - fixed])
    if min(free) <= 0:
        raise ValueError("no closed lap with these turns: free straights %r" % free)
    return free


def sample(pieces, ds=1.0):
    """Sample x, y every ds of arc length (plus the closing point at the full length)."""
    total = sum(p[0] for p in pieces)
    nsteps = int(round(total / ds))
    assert abs(nsteps * ds - total) < 1e-6, "length must be a multiple of ds"
    pts = []
    x = y = h = 0.0
    s_piece = 0.0
    k = 0
    for p in pieces:
        L, k0, k1 = p
        t_prev = 0.0
        px, py = x, y
        while k <= nsteps and k * ds <= s_piece + L + 1e-9:
            t = min(max(k * ds - s_piece, 0.0), L)
            px, py = advance((px, py, h), p, t_prev, t) if t > t_prev else (px, py)
            # advance() integrates from (px,py) at t_prev; heading is piece-relative
            t_prev = t
            pts.append((k * ds, px, py))
            k += 1
        x, y = advance((px, py, h), p, t_prev, L)
        h = heading_in_piece(h, L, k0, k1, L)
        s_piece += L
    # The last sample is the closing point; snap away the round-off (it is ~1e-9 m).
    assert math.hypot(pts[-1][1], pts[-1][2]) < 1e-4, pts[-1]
    pts[-1] = (pts[-1][0], 0.0, 0.0)
    return pts


def rotate(pts, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [(d, c * x - s * y, s * x + c * y) for d, x, y in pts]


def periodic_profile(length, base, harmonics, target_range=None):
    """harmonics: list of (n, amplitude, phase); z(s) = sum a sin(2 pi n s / L + phase).
    Integer n makes z(L) == z(0). Shifted so that its lowest point is `base` and scaled
    to target_range (both judged on a 0.25 m grid)."""
    def raw(s):
        return sum(a * math.sin(2 * math.pi * n * s / length + ph) for n, a, ph in harmonics)
    vals = [raw(i * 0.25) for i in range(int(length * 4) + 1)]
    lo = min(vals)
    scale = target_range / (max(vals) - lo)
    return lambda s: base + scale * (raw(s) - lo)


def make_synthetic(name, description, source, pts, zfun, rotate_deg=0.0):
    pts = rotate(pts, rotate_deg)
    rows = []
    n = len(pts)
    for i, (d, x, y) in enumerate(pts):
        z = zfun(d if i < n - 1 else 0.0)   # closing point: exactly the first elevation
        rows.append((d, z, x, y))
    x0, y0 = rows[0][2], rows[0][3]
    rows[-1] = (rows[-1][0], rows[0][1], x0, y0)
    # x, y and elevation get 6 decimals so that curvature and grade taken from the samples
    # are not polluted by rounding (3 decimals at 1 m spacing gives ~0.1 % / 0.001 1/m noise).
    rows = [(fmt(d), fmt(z, 6), fmt(x, 6), fmt(y, 6)) for d, z, x, y in rows]
    write_csv(os.path.join(TRACKS, name + ".csv"), rows)
    write_toml(os.path.join(TRACKS, name + ".toml"), {
        "name": name, "description": description, "source": source,
        "lap_length_m": float(rows[-1][0]),
    })


# Brooklands-like handling circuit, clockwise, 1420 m. None = straight solved for closure.
BROOKLANDS_SEGMENTS = [
    ("S", None),               # start line -> T1 (rest of the main straight)
    ("T", -90.0, 40.0, 10.0),  # T1 medium right
    ("S", 50.0),
    ("T", -45.0, 30.0, 8.0),   # T2/T3 right-left kink
    ("S", 40.0),
    ("T", 45.0, 30.0, 8.0),
    ("S", None),               # long right-hand side straight
    ("T", -90.0, 25.0, 8.0),   # T4 right
    ("S", 60.0),
    ("T", 60.0, 35.0, 8.0),    # T5 left, straight into...
    ("T", -180.0, 16.0, 6.0),  # T6 hairpin (16 m radius)
    ("S", 80.0),
    ("T", 70.0, 40.0, 8.0),    # T7 left
    ("S", None),               # diagonal back straight
    ("T", -90.0, 30.0, 8.0),   # T8 medium right
    ("S", 40.0),
    ("T", -40.0, 50.0, 10.0),  # T9 fast right onto the main straight
    ("S", 50.0),               # main straight up to the start line
]

# Hilly test loop, anticlockwise, 2000 m, radii 50-90 m.
HILLY_SEGMENTS = [
    ("S", None),
    ("T", 90.0, 60.0, 15.0),
    ("S", 150.0),
    ("T", 45.0, 80.0, 15.0),   # S-bend
    ("T", -45.0, 80.0, 15.0),
    ("S", None),
    ("T", 120.0, 50.0, 15.0),
    ("S", 100.0),
    ("T", -40.0, 90.0, 15.0),
    ("T", 100.0, 60.0, 15.0),
    ("S", None),
    ("T", 90.0, 70.0, 15.0),
    ("S", 80.0),
]


def build_synthetic():
    # brooklands-like
    free = close_loop(BROOKLANDS_SEGMENTS, 1420.0)
    pts = sample(pieces_of(BROOKLANDS_SEGMENTS, free))
    z = periodic_profile(1420.0, 10.0, [(1, 1.0, 0.4), (2, 0.45, 2.0), (3, 0.2, 0.9)], 1.5)
    make_synthetic(
        "brooklands-like",
        "Synthetic 1.42 km handling-circuit lap standing in for the SEM Europe 2019 lap at "
        "Mercedes-Benz World, Brooklands; geometry and elevation are made up, only the length is inferred",
        "Synthetic (tracks/tools/make_tracks.py): straights, one 16 m hairpin and medium bends "
        "(radii 16-50 m) with clothoid transitions, gentle 1.5 m elevation undulation. The real "
        "lap length and elevation were not found; 1420 m is inferred from a published GA study "
        "(26.6 kJ per lap at 192 km/kWh implies about 1.42 km). Not the real layout.",
        pts, z, rotate_deg=20.0)

    # flat-oval: two straights + two semicircles of radius 40 m, 1000 m, starts at the
    # beginning of the bottom straight heading +x, anticlockwise.
    R = 40.0
    straight = (1000.0 - 2 * math.pi * R) / 2.0
    oval = [(straight, 0.0, 0.0), (math.pi * R, 1 / R, 1 / R),
            (straight, 0.0, 0.0), (math.pi * R, 1 / R, 1 / R)]
    pts = sample(oval)
    make_synthetic(
        "flat-oval",
        "Analytic test track: 1000 m oval, two %.3f m straights and two 40 m radius semicircles, "
        "perfectly flat" % straight,
        "Synthetic (tracks/tools/make_tracks.py). Starts at the beginning of the bottom straight "
        "heading +x, anticlockwise; curvature 0 or 1/40 per m with no transitions; elevation 0.",
        pts, lambda s: 0.0)

    # hilly-test
    free = close_loop(HILLY_SEGMENTS, 2000.0)
    pts = sample(pieces_of(HILLY_SEGMENTS, free))
    z = periodic_profile(2000.0, 40.0, [(1, 1.0, 0.0), (2, 0.5, 1.0)], 20.0)
    make_synthetic(
        "hilly-test",
        "Synthetic 2000 m test loop with a smooth 20 m elevation range (two sinusoids in distance) "
        "and moderate curvature, for testing grade handling",
        "Synthetic (tracks/tools/make_tracks.py): straights and 50-90 m radius bends with clothoid "
        "transitions; elevation = first plus second lap harmonic in distance, scaled to run from 40 m to 60 m.",
        pts, z)


# --------------------------------------------------------------------------- checks

def read_toml(path):
    try:
        import tomllib  # Python 3.11+
    except ImportError:
        return read_toml_simple(path)
    with open(path, "rb") as f:
        return tomllib.load(f)


def read_toml_simple(path):
    out = {}
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            k, v = [p.strip() for p in line.split("=", 1)]
            if v.startswith('"'):
                out[k] = v[1:-1]
            elif v in ("true", "false"):
                out[k] = v == "true"
            else:
                out[k] = float(v) if "." in v else int(v)
    return out


def circular_moving_average(s, v, lap, window):
    """Centred moving average over +-window/2 of distance on a closed loop.
    s, v: the unique points of the lap (closing duplicate removed)."""
    n = len(s)
    half = window / 2.0
    out = []
    for i in range(n):
        acc = v[i]
        cnt = 1
        for direction in (1, -1):
            j = i
            while True:
                j += direction
                dist = abs(s[j % n] + lap * (j // n) - s[i])
                if dist > half + 1e-9 or cnt >= n:
                    break
                acc += v[j % n]
                cnt += 1
        out.append(acc / cnt)
    return out


def check_track(name):
    meta = read_toml(os.path.join(TRACKS, name + ".toml"))
    problems = []
    expected_keys = ["name", "description", "source", "profile_csv", "closed_loop", "lap_length_m",
                     "laps", "min_average_speed_kmh", "standing_start", "final_stop",
                     "grade_smoothing_m", "curvature_smoothing_m"]
    if list(meta) != expected_keys:
        problems.append("TOML keys %r" % list(meta))
    if meta["name"] != name:
        problems.append("name %r != file stem" % meta["name"])
    with open(os.path.join(TRACKS, meta["profile_csv"]), newline="") as f:
        text = f.read()
    if "\r" in text:
        problems.append("CR in CSV")
    lines = text.rstrip("\n").split("\n")
    if lines[0] != HEADER:
        problems.append("header %r" % lines[0])
    rows = [tuple(map(float, l.split(","))) for l in lines[1:]]
    d = [r[0] for r in rows]
    z = [r[1] for r in rows]
    x = [r[2] for r in rows]
    y = [r[3] for r in rows]
    lap = meta["lap_length_m"]
    if d[0] != 0.0:
        problems.append("first distance %r" % d[0])
    if any(b <= a for a, b in zip(d, d[1:])):
        problems.append("distance not strictly increasing")
    if abs(d[-1] - lap) > 1e-6:
        problems.append("last distance %.3f != lap_length_m %.3f" % (d[-1], lap))
    closure = math.hypot(x[-1] - x[0], y[-1] - y[0])
    if closure > 1.0:
        problems.append("loop closure %.3f m" % closure)
    if abs(z[-1] - z[0]) > 1e-6:
        problems.append("elevation differs at lap ends by %.3f" % (z[-1] - z[0]))
    poly = sum(math.hypot(x[i + 1] - x[i], y[i + 1] - y[i]) for i in range(len(x) - 1))

    # unique points of the loop
    su, zu, xu, yu = d[:-1], z[:-1], x[:-1], y[:-1]
    n = len(su)
    zs = circular_moving_average(su, zu, lap, meta["grade_smoothing_m"])
    ds = [(su[(i + 1) % n] - su[i]) % lap for i in range(n)]
    climb_raw = sum(max(0.0, zu[(i + 1) % n] - zu[i]) for i in range(n))
    climb = sum(max(0.0, zs[(i + 1) % n] - zs[i]) for i in range(n))
    grade_raw = max(abs(zu[(i + 1) % n] - zu[i]) / ds[i] for i in range(n))
    grade = max(abs(zs[(i + 1) % n] - zs[i]) / ds[i] for i in range(n))
    # curvature at each vertex from heading change, then smoothed over 10 m
    hd = [math.atan2(yu[(i + 1) % n] - yu[i], xu[(i + 1) % n] - xu[i]) for i in range(n)]
    kappa = []
    turning = 0.0
    for i in range(n):
        dh = (hd[i] - hd[i - 1] + math.pi) % (2 * math.pi) - math.pi
        turning += dh
        kappa.append(dh / (0.5 * (ds[i] + ds[i - 1])))
    kraw = max(abs(k) for k in kappa)
    ks = circular_moving_average(su, kappa, lap, meta["curvature_smoothing_m"])
    kmax = max(abs(k) for k in ks)
    return {
        "name": name, "points": len(rows), "lap": lap, "closure": closure, "poly": poly,
        "zmin": min(z), "zmax": max(z), "climb_raw": climb_raw, "climb": climb,
        "grade_raw": grade_raw, "grade": grade, "rmin_raw": 1 / kraw, "rmin": 1 / kmax,
        "turning_deg": math.degrees(turning), "problems": problems,
        "time_limit_s": meta["laps"] * lap / (meta["min_average_speed_kmh"] / 3.6),
    }


TRACK_NAMES = ["sem-london-2017", "sem-london-2018", "brooklands-like", "flat-oval", "hilly-test"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shared", default=DEFAULT_SHARED,
                    help="folder with sem_london_2017.csv and sem_london_2018.csv")
    ap.add_argument("--check", action="store_true", help="only check the files in tracks/")
    args = ap.parse_args()

    if not args.check:
        copy_london(args.shared, "sem_london_2017.csv", "sem-london-2017", "track2017.xlsx",
                    "Shell Eco-marathon Europe 2017 London circuit, "
                    "measured x/y/elevation, about 1.66 km, about 11 m of climb per lap")
        copy_london(args.shared, "sem_london_2018.csv", "sem-london-2018",
                    "track2018_only_values.xlsx - Munka1.csv",
                    "Shell Eco-marathon Europe 2018 London circuit, measured x/y/elevation, "
                    "940.5 m as measured (Shell quoted 970 m), about 2 m elevation range")
        build_synthetic()

    print("| track | points | lap m | closure m | polyline m | elev min..max m | climb raw m | "
          "climb 20 m-smoothed m | max grade raw/smoothed % | min radius raw/10 m-smoothed m | "
          "turning deg |")
    print("| --- " * 11 + "|")
    bad = False
    for name in TRACK_NAMES:
        if not os.path.exists(os.path.join(TRACKS, name + ".toml")):
            print("| %s | missing |" % name)
            bad = True
            continue
        r = check_track(name)
        print("| %s | %d | %.3f | %.3f | %.3f | %.3f..%.3f | %.2f | %.2f | %.2f / %.2f | %.1f / %.1f | %.1f |" % (
            r["name"], r["points"], r["lap"], r["closure"], r["poly"], r["zmin"], r["zmax"],
            r["climb_raw"], r["climb"], 100 * r["grade_raw"], 100 * r["grade"],
            r["rmin_raw"], r["rmin"], r["turning_deg"]))
        for p in r["problems"]:
            print("PROBLEM %s: %s" % (name, p))
            bad = True
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
