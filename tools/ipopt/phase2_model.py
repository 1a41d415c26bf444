"""Phase 2 of the UAAV/AUV strike (SPEC §2-§5) in numpy, values only.

An independent re-implementation of the Rust `Phase2::simulate`
(src/transcription/phase2.rs): same order of sampling moments, RK4 steps
and constraint rows, so that J2 and the feasibility verdict of a decision
vector can be compared with the Rust numbers, and so that the CasADi model
(phase2_ipopt.py) can be checked against it.

Decision vector x (6D + 1 values): D values each of q_U, r_U, a_U, q_A,
r_A, a_A collocated by time over [0, tf2] (Eqs. 17, 19), then tf2.
States are [x, y, z, V, theta, phi], z positive downward (SPEC §2).
"""

import json
import math
import sys
import tomllib

import numpy as np


# --------------------------------------------------------------------------
# Scenario and start


class Scenario:
    """The settings phase 2 needs, read from a scenario TOML (the same
    mapping as src/scenario/mod.rs `constraints()`)."""

    def __init__(self, path):
        with open(path, "rb") as f:
            s = tomllib.load(f)
        self.name = s["name"]
        self.dt = float(s["mission"]["dt_s"])
        self.margin = float(s["mission"]["strict_margin_m"])
        self.uaav_air = dict(s["uaav"]["air"])
        self.uaav_water = dict(s["uaav"]["water"])
        self.auv = dict(s["auv"]["limits"])
        self.v_cri = float(s["uaav"]["v_cri_mps"])
        self.z_cri = float(s["uaav"]["z_cri_m"])
        self.d_safe = float(s["strike"]["d_safe_m"])
        self.theta_min = math.radians(s["strike"]["theta_min_deg"])
        self.phi_min = math.radians(s["strike"]["phi_min_deg"])
        self.debris = [(np.array(d["center"], float), float(d["radius_m"]))
                       for d in s.get("debris", [])]
        sb = s["seabed"]
        self.seabed = (float(sb["depth_m"]), float(sb["slope_x"]),
                       float(sb["slope_y"]), float(sb["clearance_m"]))
        self.points = int(s["collocation"]["points"])
        self.lower_bound = 0.5 * self.d_safe  # SPEC §4, the triangle bound

    def uaav_limits(self, z):
        """Eqs. 2, 3, 5: the UAAV's limits of its medium (water when z >= 0)."""
        return self.uaav_water if z >= 0.0 else self.uaav_air


class Start:
    """One seed's phase-2 start as exported by the Rust harness."""

    def __init__(self, d):
        self.seed = d["seed"]
        self.start_time = float(d["start_time"])
        self.uaav0 = np.array(d["uaav0"], float)
        self.auv0 = np.array(d["auv0"], float)
        self.target_start = np.array(d["target_start"], float)
        self.target_velocity = np.array(d["target_velocity"], float)
        self.tf2_box = tuple(d["tf2_box"])
        self.lower = np.array(d["lower"], float)
        self.upper = np.array(d["upper"], float)
        self.raw = d

    def target_at(self, tf):
        """Planned target centre p_T at phase time tf (mission time
        start_time + tf)."""
        return self.target_start + self.target_velocity * (self.start_time + tf)


def load_starts(path):
    with open(path) as f:
        d = json.load(f)
    return d, [Start(s) for s in d["seeds"]]


# --------------------------------------------------------------------------
# Collocation (Eqs. 17, 19) and the final-time split


def chebyshev_nodes(points):
    """Eq. 17 mapped onto [0, 1]: z_m = cos((n - m) pi / n), m = 0..n."""
    n = points - 1
    return np.array([0.5 * (math.cos(math.pi * (n - m) / n) + 1.0)
                     for m in range(points)])


def locate(nodes, u):
    """Segment index i and weight of its right end for unit coordinate u,
    clamped outside [0, 1] (collocation.rs `locate`)."""
    last = len(nodes) - 1
    if u <= 0.0 or math.isnan(u):
        return 0, 0.0
    if u >= 1.0:
        return last - 1, 1.0
    right = min(int(np.sum(nodes <= u)), last)
    i = right - 1
    return i, (u - nodes[i]) / (nodes[right] - nodes[i])


def interpolate(i, w, values):
    """Eq. 19: linear interpolation between points i and i + 1."""
    left = values[i]
    return left + (values[i + 1] - left) * w


def controls_at(x, d, i, w):
    """Both vehicles' controls (q, r, a) at a located segment."""
    uu = np.array([interpolate(i, w, x[c * d:(c + 1) * d]) for c in range(3)])
    ua = np.array([interpolate(i, w, x[c * d:(c + 1) * d]) for c in range(3, 6)])
    return uu, ua


def split_final_time(tf, dt):
    """SPEC §2: tf = whole*dt + last with 0 < last <= dt (mod.rs)."""
    whole = max(math.ceil(tf / dt) - 1.0, 0.0)
    return int(whole), tf - whole * dt


# --------------------------------------------------------------------------
# Eq. 1 and RK4


def derivative(s, u):
    """Eq. 1: position rates from V, theta, phi; V' = a, theta' = q, phi' = r."""
    _, _, _, v, th, ph = s
    return np.array([v * math.cos(th) * math.cos(ph),
                     v * math.cos(th) * math.sin(ph),
                     v * math.sin(th), u[2], u[0], u[1]])


def rk4_step(s, u, h):
    """Classical RK4 with the control held over the step (SPEC §2;
    dynamics.rs `textbook_rk4_step`)."""
    k1 = derivative(s, u)
    k2 = derivative(s + 0.5 * h * k1, u)
    k3 = derivative(s + 0.5 * h * k2, u)
    k4 = derivative(s + h * k3, u)
    return s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


# --------------------------------------------------------------------------
# Constraint rows (constraints.rs), each a signed violation (<= 0 satisfied)


def control_ratio(u, lim):
    """Eqs. 2-4: max(|q|/q_max, |r|/r_max, |a|/a_max) - 1."""
    return max(abs(u[0]) / lim["q_max"], abs(u[1]) / lim["r_max"],
               abs(u[2]) / lim["a_max"]) - 1.0


def speed_row(v, v_max):
    """Eqs. 5, 10: 0 <= V <= v_max."""
    return max(-v, v - v_max)


def environment_rows(sc, s):
    """Eq. 11 (every debris sphere, only when under water z >= 0) and
    Eq. 12 (seabed: z <= depth + slope_x x + slope_y y - clearance)."""
    rows = []
    if s[2] >= 0.0:
        for c, rho in sc.debris:
            rows.append(("debris", -np.linalg.norm(s[:3] - c) + rho))
    depth, sx, sy, clear = sc.seabed
    rows.append(("seabed", s[2] - (s[0] * sx + s[1] * sy + depth) + clear))
    return rows


def wrap_angle(a):
    """Wrap to (-pi, pi] (constraints.rs `wrap_angle`)."""
    turns = math.floor((math.pi - a) / (2.0 * math.pi))
    w = a + 2.0 * math.pi * turns
    if w > math.pi:
        w -= 2.0 * math.pi
    elif w <= -math.pi:
        w += 2.0 * math.pi
    return w


def strike_row(sc, su, sa):
    """Eq. 14, a disjunction: min(theta_min - |dtheta|, phi_min - |dphi|)."""
    dth = abs(wrap_angle(su[4] - sa[4]))
    dph = abs(wrap_angle(su[5] - sa[5]))
    return min(-dth + sc.theta_min, -dph + sc.phi_min)


def surface_rows(sc, s0, s1):
    """Eq. 6 with the crossing rule over one UAAV interval: when the
    segment reaches |z| <= z_cri, both ends need V <= V_cri; otherwise the
    row is min(V - V_cri, -d), d > 0 the distance from the band."""
    z0, z1 = s0[2], s1[2]
    lo, hi = min(z0, z1), max(z0, z1)
    d = max(lo - sc.z_cri, -hi - sc.z_cri)
    out = []
    for v in (s0[3], s1[3]):
        excess = v - sc.v_cri
        out.append(("surface_speed", excess if d <= 0.0 else min(excess, -d)))
    return out


def vehicle_rows(sc, s, u, uaav):
    """One vehicle's own rows at one moment: control (if applied), speed,
    environment (`uaav_sample` / `auv_sample`)."""
    lim = sc.uaav_limits(s[2]) if uaav else sc.auv
    fam = "uaav" if uaav else "auv"
    rows = []
    if u is not None:
        rows.append(("control_" + fam, control_ratio(u, lim)))
    rows.append(("speed_" + fam, speed_row(s[3], lim["v_max"])))
    return rows + environment_rows(sc, s)


def pair_rows(sc, su, sa):
    """Eq. 9 (both z >= margin) and Eq. 13 (separation >= d_safe)."""
    return [("submerged", -su[2] + sc.margin), ("submerged", -sa[2] + sc.margin),
            ("separation", -np.linalg.norm(su[:3] - sa[:3]) + sc.d_safe)]


# --------------------------------------------------------------------------
# The simulation


def simulate(sc, st, x, record=False):
    """`Phase2::simulate`: returns (J2, rows, trajectory). rows is a list
    of (family, value) in the Rust order; trajectory (if record) the lists
    of UAAV and AUV states at every sampling moment, then the final."""
    d = sc.points
    nodes = chebyshev_nodes(d)
    x = np.asarray(x, float)
    tf = x[6 * d]
    whole, rem = split_final_time(tf, sc.dt)
    su, sa = st.uaav0.copy(), st.auv0.copy()
    rows, traj_u, traj_a = [], [su], [sa]
    for k in range(whole + 1):
        t = k * sc.dt
        i, w = locate(nodes, t / tf)
        uu, ua = controls_at(x, d, i, w)
        rows += vehicle_rows(sc, su, uu, True)
        rows += vehicle_rows(sc, sa, ua, False)
        rows += pair_rows(sc, su, sa)
        h = rem if k == whole else sc.dt
        nu = rk4_step(su, uu, h)
        rows += surface_rows(sc, su, nu)
        su = nu
        sa = rk4_step(sa, ua, h)
        traj_u.append(su)
        traj_a.append(sa)
    rows += vehicle_rows(sc, su, None, True)
    rows += vehicle_rows(sc, sa, None, False)
    rows += pair_rows(sc, su, sa)
    rows.append(("strike_angle", strike_row(sc, su, sa)))
    pt = st.target_at(tf)
    j2 = max(np.linalg.norm(su[:3] - pt), np.linalg.norm(sa[:3] - pt))
    return j2, rows, (traj_u, traj_a) if record else None


def verdict(rows):
    """Strict verdict: every row <= 0 (a NaN is a violation); returns
    (feasible, max violation, its family)."""
    worst, fam = 0.0, ""
    feasible = True
    for f, v in rows:
        if not (v <= 0.0):
            feasible = False
            if math.isnan(v) or v > worst:
                worst, fam = (math.inf if math.isnan(v) else v), f
    return feasible, worst, fam


def validate(json_path, toml_path):
    """Compares numpy J2 and verdict of x_pso and x_ours with the Rust
    numbers of every seed; returns the worst relative J2 discrepancy."""
    sc = Scenario(toml_path)
    _, starts = load_starts(json_path)
    worst = 0.0
    mismatches = 0
    for st in starts:
        for key in ("pso", "ours"):
            x = st.raw["x_" + key]
            j2, rows, _ = simulate(sc, st, x)
            ok, viol, fam = verdict(rows)
            rel = abs(j2 - st.raw["objective_" + key]) / abs(st.raw["objective_" + key])
            worst = max(worst, rel)
            if ok != st.raw["feasible_" + key]:
                mismatches += 1
                print(f"seed {st.seed} {key}: verdict numpy {ok} ({fam} {viol:.3e})"
                      f" vs Rust {st.raw['feasible_' + key]}")
    print(f"{sc.name}: {len(starts)} seeds, worst relative J2 discrepancy "
          f"{worst:.3e}, verdict mismatches {mismatches}")
    return worst, mismatches


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: phase2_model.py STARTS.json SCENARIO.toml  (validates)")
    validate(sys.argv[1], sys.argv[2])
