"""Phase 1 of the UAAV/AUV mission (SPEC §2-§5) in numpy, values only.

An independent re-implementation of the Rust `Phase1FreeTime::simulate`
(src/transcription/phase1_free.rs -> `Phase1::simulate_to` in
phase1.rs): the UAAV flies in air, dives and must make contact with the
static AUV at the free, continuous final time tf1 (Eq. 7); J1 = tf1
(Eq. 15). Same order of sampling moments, RK4 steps and constraint rows
as the Rust code, so that tf1 and the strict verdict of a decision vector
can be compared with the Rust checker, and so that the CasADi model
(phase1_ipopt.py) can be checked against it.

Decision vector x (3D + 1 values): D values each of q_U, r_U, a_U
collocated by HEIGHT over [z_U(t0), z_end] (Eqs. 17-19; end values held
outside), then tf1. States are [x, y, z, V, theta, phi], z positive
downward, air z < 0, water z >= 0 (SPEC §2).

The rows are those of the Rust `Recorder` sink, the checker's: one row per
constraint (no smooth pieces) and Eq. 11 only under water.
"""

import json
import math
import sys
import tomllib

import numpy as np

import phase2_model as pm

# Family names of the Rust checker (Debug of `Family`), in report order.
FAMILIES = ["control_uaav", "control_auv", "speed_uaav", "surface_speed", "contact",
            "submerged", "speed_auv", "debris", "seabed", "separation", "strike_angle"]
RUST_NAMES = {"control_uaav": "ControlUaav", "control_auv": "ControlAuv",
              "speed_uaav": "SpeedUaav", "surface_speed": "SurfaceSpeed",
              "contact": "Contact", "submerged": "Submerged", "speed_auv": "SpeedAuv",
              "debris": "Debris", "seabed": "Seabed", "separation": "Separation",
              "strike_angle": "StrikeAngle"}


class Scenario1(pm.Scenario):
    """The phase-2 settings (phase2_model.Scenario) plus what phase 1
    needs: start states, d_com (Eq. 7), the height collocation's ends
    (Eq. 18) and phase1.max_time_s."""

    def __init__(self, path):
        super().__init__(path)
        with open(path, "rb") as f:
            s = tomllib.load(f)
        self.d_com = float(s["strike"]["d_com_m"])
        self.z_end = float(s["phase1"]["z_end_m"])
        self.max_time = float(s["phase1"]["max_time_s"])
        self.uaav0 = start_state(s["uaav"]["start"])
        self.auv0 = start_state(s["auv"]["start"])
        self.z_start = float(self.uaav0[2])
        # Eq. 11 for a sphere whose top is at or below the surface holds in
        # air by geometry (environment.rs `wholly_submerged`).
        self.wholly_submerged = [c[2] >= rho for c, rho in self.debris]

    def unit_height(self, z):
        """Eq. 18: depth z as the collocation's unit coordinate."""
        return (z - self.z_start) / (self.z_end - self.z_start)


def start_state(d):
    """A TOML start (position_m, speed_mps, theta_rad, phi_rad) as a state."""
    p = d["position_m"]
    return np.array([p[0], p[1], p[2], d["speed_mps"], d["theta_rad"], d["phi_rad"]], float)


def load_starts(path):
    with open(path) as f:
        return json.load(f)


# --------------------------------------------------------------------------
# Rows (constraints.rs), each (family, signed value), <= 0 satisfied


def uaav_control(sc, nodes, x, z):
    """Eq. 19 by height: the UAAV's (q, r, a) at depth z, end values held
    above z_U(t0) and below z_end (phase1.rs `control`)."""
    d = sc.points
    i, w = pm.locate(nodes, sc.unit_height(z))
    return np.array([pm.interpolate(i, w, x[c * d:(c + 1) * d]) for c in range(3)])


def uaav_rows(sc, s, u):
    """`uaav_sample`: Eqs. 2-3 (if u is applied) with the limits of the
    UAAV's medium, Eq. 5, then Eqs. 11 (under water only) and 12."""
    lim = sc.uaav_limits(s[2])
    rows = []
    if u is not None:
        rows.append(("control_uaav", pm.control_ratio(u, lim)))
    rows.append(("speed_uaav", pm.speed_row(s[3], lim["v_max"])))
    return rows + pm.environment_rows(sc, s)


def auv_rows(sc):
    """`auv_sample` of the static AUV with zero control: Eqs. 4, 10, 11,
    12, all constants in phase 1 (SPEC §3: V_A = 0 until contact)."""
    s = sc.auv0
    rows = [("control_auv", pm.control_ratio(np.zeros(3), sc.auv)),
            ("speed_auv", pm.speed_row(s[3], sc.auv["v_max"]))]
    return rows + pm.environment_rows(sc, s)


def contact_row(sc, s):
    """Eq. 7 with the strict margin: max(-z_U + margin, |p_U - p_A| - d_com)."""
    return max(-s[2] + sc.margin, np.linalg.norm(s[:3] - sc.auv0[:3]) - sc.d_com)


# --------------------------------------------------------------------------
# The simulation


def simulate(sc, x, record=False):
    """`Phase1FreeTime::simulate` (phase1.rs `simulate_to`): returns
    (tf1, rows, trajectory). rows is the list of (family, value) in the
    Rust order; trajectory (if record) the UAAV's states at the moments
    0, dt, ..., whole dt, then at tf1 (the last step of length
    tf1 - whole dt, SPEC §2 `split_final_time`)."""
    x = np.asarray(x, float)
    nodes = pm.chebyshev_nodes(sc.points)
    tf = float(x[3 * sc.points])
    whole, last = pm.split_final_time(tf, sc.dt)
    rows = auv_rows(sc)
    s = sc.uaav0.copy()
    traj = [s]
    for k in range(whole + 1):
        u = uaav_control(sc, nodes, x, s[2])
        rows += uaav_rows(sc, s, u)
        h = last if k == whole else sc.dt
        nxt = pm.rk4_step(s, u, h)
        rows += pm.surface_rows(sc, s, nxt)
        s = nxt
        traj.append(s)
    rows += uaav_rows(sc, s, None)
    rows.append(("contact", contact_row(sc, s)))
    return tf, rows, traj if record else None


def verdict(rows):
    """The checker's verdict (violations.rs): feasible when every family's
    worst value is <= 0 (NaN violated); max violation (0 when feasible);
    the family of the largest worst value, ties to the later family and
    -0.0 < +0.0 (Rust `max_by` with `total_cmp`)."""
    worst = {f: -math.inf for f in FAMILIES}
    for f, v in rows:
        if v > worst[f] or math.isnan(v):
            worst[f] = v
    feasible = all(not (w > 0.0 or math.isnan(w)) for w in worst.values())
    viol = 0.0
    for w in worst.values():
        viol = math.inf if math.isnan(w) else max(viol, w)

    def total(v):
        return (math.inf, 0) if math.isnan(v) else (v, math.copysign(1.0, v))

    fam = FAMILIES[0]
    for f in FAMILIES:
        if total(worst[f]) >= total(worst[fam]):
            fam = f
    return feasible, viol, RUST_NAMES[fam]


def validate(json_path, toml_path):
    """Compares the numpy verdict of x_pso and x_ours of every seed with
    the Rust feasible_pso / feasible_ours; returns the mismatch count."""
    sc = Scenario1(toml_path)
    data = load_starts(json_path)
    mismatches = 0
    for st in data["seeds"]:
        for key in ("pso", "ours"):
            tf, rows, _ = simulate(sc, st["x_" + key])
            ok, viol, fam = verdict(rows)
            dtf = abs(tf - st["objective_" + key])
            if ok != st["feasible_" + key] or dtf > 0.0:
                mismatches += 1
                print(f"seed {st['seed']} {key}: numpy {ok} ({fam} {viol:.3e}) tf1 {tf}"
                      f" vs Rust {st['feasible_' + key]} {st['objective_' + key]}")
    print(f"{sc.name}: {len(data['seeds'])} seeds x 2 points, verdict mismatches {mismatches}")
    return mismatches


def perturb(json_path, toml_path, out_path, scales=(1e-3, 1e-2, 0.1, 0.5), seed=1):
    """Writes perturbed points (lines `seed x_1 ... x_61`) for the Rust
    checker and prints the numpy verdicts of the same points: controls
    moved by scale x their box half-width, tf1 by scale x 2 s, clipped
    into the box; also the exact x_pso / x_ours and tf1 cell edges."""
    sc = Scenario1(toml_path)
    data = load_starts(json_path)
    rng = np.random.default_rng(seed)
    with open(out_path, "w") as f:
        for st in data["seeds"][:5]:
            lo, hi = np.array(st["lower"]), np.array(st["upper"])
            points = []
            for key in ("x_pso", "x_ours"):
                x = np.array(st[key])
                for sc_ in scales:
                    dx = rng.uniform(-1, 1, len(x)) * sc_ * 0.5 * (hi - lo)
                    dx[-1] = rng.uniform(-1, 1) * sc_ * 2.0
                    points.append(np.clip(x + dx, lo, hi))
                y = x.copy()
                y[-1] = math.floor(x[-1]) - 1e-9 if x[-1] > 2 else x[-1]
                points.append(y)
            for x in points:
                tf, rows, _ = simulate(sc, x)
                ok, viol, fam = verdict(rows)
                print(f"seed {st['seed']}: tf1 {tf:.6f}, feasible {str(ok).lower()}, "
                      f"max violation {viol:.3e} ({fam})")
                f.write(" ".join([str(st["seed"])] + [repr(float(v)) for v in x]) + "\n")


if __name__ == "__main__":
    if len(sys.argv) == 3:
        validate(sys.argv[1], sys.argv[2])
    elif len(sys.argv) == 5 and sys.argv[1] == "perturb":
        perturb(sys.argv[2], sys.argv[3], sys.argv[4])
    else:
        sys.exit("usage: phase1_model.py STARTS.json SCENARIO.toml   (validates)\n"
                 "       phase1_model.py perturb STARTS.json SCENARIO.toml OUT.txt")
