"""Phase 2 (SPEC §2-§5) solved by IPOPT through CasADi, lifted form.

An independent solver of the same transcription as the Rust `Phase2`
(see phase2_model.py for the numpy re-simulation it is checked against),
so that the Rust SQP can be timed beside IPOPT on the same starts.

Lifted form (SPEC §5, "Lifting"): decision variables are the 6D
collocated controls, tf2, the states of both vehicles at every sampling
moment after the first, and the epigraph variable t of the objective.
RK4 defects x_{k+1} - RK4(x_k, u_k, h_k) = 0 (Eq. 1, SPEC §2) tie the
states to the controls; every constraint row of `Phase2::simulate` that
depends on the variables is imposed at every moment, tightened by
TIGHTEN so that a converged point passes the strict Rust verdict.

Modelling choices (see README.md):
- Number of steps fixed to that of the start's tf2: tf2 is boxed to the
  start's cell (W dt, (W + 1) dt] (split_final_time) intersected with the
  scenario's tf2 box.
- Control interpolation (Eq. 19): exact, an if_else chain over the
  collocation segments each moment can reach inside the tf2 box
  (--segments exact, default), or the start's segment of every moment
  with tf2 boxed further so that no moment changes segment
  (--segments fixed, as the Rust `lifted_cell`).
- Eq. 6 crossing rule and Eq. 14 disjunction: their active piece is
  chosen from the start's trajectory and kept fixed.
- Eqs. 2-4 (control ratio rows) are implied by the box of the controls
  (linear interpolation stays inside it) and left out, as in the Rust
  lifted model; Eqs. 5, 9, 10 become bounds of the lifted states.
"""

import csv
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lifted_nlp import (TIGHTEN, LiftedNlp, Rows, edge_of,  # noqa: E402
                        ipopt_options, parse_seeds, parser)

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
import phase2_model as pm  # noqa: E402



# --------------------------------------------------------------------------
# Symbolic pieces


def rk4_function():
    """One classical RK4 step of Eq. 1 with the control held (SPEC §2)."""
    s = ca.SX.sym("s", 6)
    u = ca.SX.sym("u", 3)
    h = ca.SX.sym("h")

    def f(y):
        v, th, ph = y[3], y[4], y[5]
        return ca.vertcat(v * ca.cos(th) * ca.cos(ph), v * ca.cos(th) * ca.sin(ph),
                          v * ca.sin(th), u[2], u[0], u[1])

    k1 = f(s)
    k2 = f(s + 0.5 * h * k1)
    k3 = f(s + 0.5 * h * k2)
    k4 = f(s + h * k3)
    return ca.Function("rk4", [s, u, h], [s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)])


def segment_value(nodes, values, u, segments):
    """Eq. 19 at unit coordinate u over the candidate segments (ascending):
    an if_else chain, exact for u inside the candidates' span (the same
    choice of segment as collocation.rs `locate`)."""
    def on(i):
        w = (u - nodes[i]) / (nodes[i + 1] - nodes[i])
        return values[i] + (values[i + 1] - values[i]) * w

    expr = on(segments[-1])
    for i in reversed(segments[:-1]):
        expr = ca.if_else(u < nodes[i + 1], on(i), expr)
    return expr


def fixed_segment_cell(nodes, dt, whole, tf, lo, hi):
    """Narrows (lo, hi) so that no moment k <= whole changes segment
    (the Rust `lifted_cell`)."""
    for k in range(1, whole + 1):
        t = k * dt
        i, _ = pm.locate(nodes, t / tf)
        left, right = nodes[i], nodes[i + 1]
        if right < 1.0:
            lo = max(lo, t / right)
        if left > 0.0:
            hi = min(hi, t / left)
    return lo, hi


# --------------------------------------------------------------------------
# The NLP of one seed


class LiftedPhase2(LiftedNlp):
    """The lifted NLP of one seed, built once around a reference point
    (x_pso) that fixes the number of steps, the tf2 box and the active
    pieces of Eqs. 6 and 14."""

    def __init__(self, sc, st, x_ref, segments="exact", options=None):
        self.sc, self.st = sc, st
        d = sc.points
        self.d = d
        nodes = pm.chebyshev_nodes(d)
        tf_ref = float(x_ref[6 * d])
        whole, _ = pm.split_final_time(tf_ref, sc.dt)
        self.whole = whole
        lo = max(whole * sc.dt, st.tf2_box[0])
        hi = min((whole + 1) * sc.dt, st.tf2_box[1])
        if segments == "fixed":
            lo, hi = fixed_segment_cell(nodes, sc.dt, whole, tf_ref, lo, hi)
        self.tf_box = (lo, hi)
        self.cell = (whole * sc.dt, (whole + 1) * sc.dt)

        # Reference trajectory: active pieces of Eqs. 6 and 14.
        _, _, (ref_u, ref_a) = pm.simulate(sc, st, x_ref, record=True)

        m = whole + 1  # lifted moments 1..whole+1
        C = ca.SX.sym("c", 6 * d)
        tf = ca.SX.sym("tf")
        XU = ca.SX.sym("xu", 6, m)
        XA = ca.SX.sym("xa", 6, m)
        t_epi = ca.SX.sym("t")
        self.n_c, self.m = 6 * d, m
        w = ca.vertcat(C, tf, ca.vec(XU), ca.vec(XA), t_epi)
        lbw = list(st.lower[:6 * d]) + [lo]
        ubw = list(st.upper[:6 * d]) + [hi]

        # Bounds of lifted states: Eq. 9 (z >= margin), Eqs. 5 and 10 (0 <= V <= v_max).
        inf = math.inf
        for vmax in (sc.uaav_water["v_max"], sc.auv["v_max"]):
            lo_s = [-inf, -inf, sc.margin + TIGHTEN, TIGHTEN, -inf, -inf]
            hi_s = [inf, inf, inf, vmax - TIGHTEN, inf, inf]
            lbw += lo_s * m
            ubw += hi_s * m
        lbw.append(0.0)
        ubw.append(inf)

        rk4 = rk4_function()
        rows = Rows()
        leq = rows.leq

        def state(X, x0, k):
            return ca.DM(x0) if k == 0 else X[:, k - 1]

        # Defects (multiple shooting) with the exact or fixed control interpolation.
        for k in range(whole + 1):
            t = k * sc.dt
            u = t / tf
            if k == 0:
                cands = [0]
            elif segments == "fixed":
                cands = [pm.locate(nodes, t / tf_ref)[0]]
            else:
                i_lo = pm.locate(nodes, t / hi)[0]
                i_hi = pm.locate(nodes, t / lo)[0]
                cands = list(range(i_lo, i_hi + 1))
            ctrl = []
            for c in range(6):
                vals = C[c * d:(c + 1) * d]
                if k == 0:
                    ctrl.append(vals[0])
                else:
                    ctrl.append(segment_value(nodes, vals, u, cands))
            h = tf - whole * sc.dt if k == whole else sc.dt
            for X, x0, uk in ((XU, st.uaav0, ctrl[:3]), (XA, st.auv0, ctrl[3:])):
                nxt = rk4(state(X, x0, k), ca.vertcat(*uk), h)
                rows.defect(X[:, k] - nxt)

        depth, sx, sy, clear = sc.seabed
        for k in range(1, m + 1):
            for X in (XU, XA):
                p = X[0:3, k - 1]
                # Eq. 12: z - floor + clearance <= 0.
                leq(p[2] - (p[0] * sx + p[1] * sy + depth) + clear, -TIGHTEN)
                # Eq. 11: |p - c| >= rho, squared.
                for cen, rho in sc.debris:
                    dd = p - ca.DM(cen)
                    leq(-ca.dot(dd, dd), -(rho + TIGHTEN) ** 2)
            # Eq. 13: |p_U - p_A| >= d_safe, squared.
            dd = XU[0:3, k - 1] - XA[0:3, k - 1]
            leq(-ca.dot(dd, dd), -(sc.d_safe + TIGHTEN) ** 2)

        # Eq. 6, crossing rule: piece fixed from the reference trajectory.
        self.surface_pieces = []
        for k in range(whole + 1):
            z0, z1 = ref_u[k][2], ref_u[k + 1][2]
            reached = max(min(z0, z1) - sc.z_cri, -max(z0, z1) - sc.z_cri) <= 0.0
            self.surface_pieces.append("speed" if reached else "depth")
            for j in (k, k + 1):
                if j == 0:
                    continue  # constant row of the fixed start
                if reached:
                    leq(XU[3, j - 1], sc.v_cri - TIGHTEN)
                else:
                    leq(-XU[2, j - 1], -(sc.z_cri + TIGHTEN))

        # Eq. 14: the disjunction's piece (and the wrap of its difference)
        # fixed from the reference end: theta_min <= s (delta + 2 pi n) <= pi.
        su, sa = ref_u[-1], ref_a[-1]
        pieces = []
        for idx, lim in ((4, sc.theta_min), (5, sc.phi_min)):
            delta = su[idx] - sa[idx]
            wrapped = pm.wrap_angle(delta)
            pieces.append((lim - abs(wrapped), idx, lim, wrapped - delta,
                            1.0 if wrapped >= 0.0 else -1.0))
        _, idx, lim, shift, sign = min(pieces)
        self.strike_piece = ("pitch" if idx == 4 else "yaw", sign, shift)
        expr = sign * (XU[idx, m - 1] - XA[idx, m - 1] + shift)
        rows.between(expr, lim + TIGHTEN, math.pi)

        # Eq. 16 in epigraph form: |p - p_T(tf)|^2 <= t for both vehicles.
        pt = ca.DM(st.target_start) + ca.DM(st.target_velocity) * (st.start_time + tf)
        for X in (XU, XA):
            dd = X[0:3, m - 1] - pt
            leq(ca.dot(dd, dd) - t_epi, 0.0)

        self.lbw, self.ubw = np.array(lbw), np.array(ubw)
        nlp = {"x": w, "f": t_epi, "g": self.set_rows(rows)}
        self.build_solver("phase2", nlp, options)

    # ----------------------------------------------------------------------

    def guess_same(self, x):
        """Initialisation (a): controls and tf2 of x (x_pso), lifted
        states from simulating it (the Rust refinement's start)."""
        x = np.asarray(x, float)
        _, _, (tu, ta) = pm.simulate(self.sc, self.st, x, record=True)
        if len(tu) - 1 != self.m:
            raise ValueError("start has another number of steps")
        pt = self.st.target_at(x[-1])
        t0 = max(np.sum((tu[-1][:3] - pt) ** 2), np.sum((ta[-1][:3] - pt) ** 2))
        return np.concatenate([x, np.ravel(np.array(tu[1:]), order="C"),
                               np.ravel(np.array(ta[1:]), order="C"), [t0]])

    def guess_straight(self, tf):
        """Initialisation (b): controls zero, tf2 given; each vehicle's
        states on the straight line from its start to an aim point beside
        the target at tf2, at the constant speed that gets it there, its
        pitch and yaw those of the line. The aim points lie d_safe/2 + 1 m
        from p_T(tf2), on either side horizontally across the mean
        approach direction, so that Eq. 13 can hold at the end."""
        sc, st = self.sc, self.st
        pt = st.target_at(tf)
        mean = 0.5 * (st.uaav0[:3] + st.auv0[:3]) - pt
        across = np.array([-mean[1], mean[0], 0.0])
        across /= max(np.linalg.norm(across), 1e-12)
        off = (0.5 * sc.d_safe + 1.0) * across
        states = []
        for s0, aim in ((st.uaav0, pt + off), (st.auv0, pt - off)):
            line = aim - s0[:3]
            dist = np.linalg.norm(line)
            th = math.asin(line[2] / dist)
            ph = math.atan2(line[1], line[0])
            ph += 2 * math.pi * round((s0[5] - ph) / (2 * math.pi))
            rows = []
            for k in range(1, self.m + 1):
                tk = min(k * sc.dt, tf)
                p = s0[:3] + line * tk / tf
                rows.append([p[0], p[1], p[2], dist / tf, th, ph])
            states.append(np.ravel(np.array(rows), order="C"))
        t0 = (0.5 * sc.d_safe + 1.0) ** 2
        return np.concatenate([np.zeros(self.n_c), [tf], states[0], states[1], [t0]])


# --------------------------------------------------------------------------
# Command line


def main():
    ap = parser(__doc__, "starts JSON from the Rust exporter")
    ap.add_argument("--init", choices=["same", "straight"], default="same")
    ap.add_argument("--segments", choices=["exact", "fixed"], default="exact")
    a = ap.parse_args()

    sc = pm.Scenario(a.scenario)
    options = ipopt_options(a.ipopt)
    _, starts = pm.load_starts(a.starts)
    by_seed = {s.seed: s for s in starts}
    seeds = parse_seeds(a.seeds, list(by_seed))
    stem = os.path.join(a.out, f"ipopt_{sc.name}_{a.init}{a.tag}")
    print(f"{sc.name}, init {a.init}, segments {a.segments}, options {options}; tf2 boxed to the "
          f"start's cell (W dt, (W+1) dt] within tf2_box; tighten {TIGHTEN}")
    with open(stem + ".csv", "w", newline="") as fc, open(stem + ".txt", "w") as ft:
        out = csv.writer(fc)
        out.writerow(["seed", "status", "iterations", "solve_wall_s", "build_wall_s",
                      "j2", "tf2", "tf2_lo", "tf2_hi", "edge", "numpy_feasible",
                      "numpy_max_violation", "surface_speed_pieces", "strike_piece"])
        for seed in seeds:
            st = by_seed[seed]
            x_ref = np.array(st.raw["x_pso"], float)
            t0 = time.perf_counter()
            nlp = LiftedPhase2(sc, st, x_ref, a.segments, options)
            build = time.perf_counter() - t0
            w0 = nlp.guess_same(x_ref) if a.init == "same" else nlp.guess_straight(x_ref[-1])
            x, status, iters, wall = nlp.solve(w0)
            j2, rows, _ = pm.simulate(sc, st, x)
            ok, viol, fam = pm.verdict(rows)
            tf = x[-1]
            lo, hi = nlp.tf_box
            edge = edge_of(tf, nlp.tf_box, nlp.cell)
            n_speed = nlp.surface_pieces.count("speed")
            out.writerow([seed, status, iters, f"{wall:.6f}", f"{build:.6f}", repr(float(j2)),
                          repr(float(tf)), repr(float(lo)), repr(float(hi)), edge, ok, repr(float(viol)),
                          f"{n_speed}/{len(nlp.surface_pieces)}",
                          f"{nlp.strike_piece[0]}{'+' if nlp.strike_piece[1] > 0 else '-'}"])
            fc.flush()
            ft.write(" ".join([str(seed)] + [repr(float(v)) for v in x]) + "\n")
            ft.flush()
            print(f"seed {seed:3d} {status:28s} it {iters:4d} solve {wall:7.3f}s "
                  f"build {build:6.3f}s J2 {j2:.9f} tf2 {tf:.4f} [{lo:.3f},{hi:.3f}]"
                  f"{' ' + edge if edge else ''} numpy {'ok' if ok else 'VIOL ' + fam + f' {viol:.2e}'}",
                  flush=True)


if __name__ == "__main__":
    main()
