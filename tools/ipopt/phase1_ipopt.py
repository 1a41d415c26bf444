"""Phase 1 (SPEC §2-§5) solved by IPOPT through CasADi, lifted form.

An independent solver of the same transcription as the Rust
`Phase1FreeTime` (see phase1_model.py for the numpy re-simulation it is
checked against): the UAAV dives from the air and must make contact with
the static AUV (Eq. 7) at the continuous final time tf1; J1 = tf1
(Eq. 15).

Lifted form (SPEC §5, "Lifting"): decision variables are the 3D
height-collocated controls, tf1 and the UAAV's states at every sampling
moment after the first (the last one at tf1). RK4 defects
x_{k+1} - RK4(x_k, u_k, h_k) = 0 (Eq. 1, SPEC §2) tie the states to the
controls; every row of `Phase1::simulate_to` that depends on the
variables is imposed, tightened by TIGHTEN so that a converged point
passes the strict Rust verdict.

Modelling choices (see README.md, "Phase 1"):
- Number of steps fixed to that of the start's tf1: tf1 is boxed to the
  start's cell [W dt, (W + 1) dt] (split_final_time) within the box
  [dt, phase1.max_time_s]. `--cells descend` re-solves in the next lower
  cell while the result ends on the lower edge of its cell.
- Control interpolation by height (Eqs. 18-19): each moment's start
  piece (segment, or a held end) fixed, its lifted height bounded to that
  piece (--segments fixed, default); or an if_else chain over every piece
  (--segments exact: exact everywhere, but IPOPT is slow and stalls on it,
  see README.md), or over the start's piece +- K with the height bounded
  to those (--segments windowK).
- Medium (air z < 0 / water z >= 0) of every moment fixed from the start
  trajectory (--medium fixed, default; it sets the limits of Eqs. 2-3, 5
  and whether Eq. 11 applies), or left free when the rows do not depend
  on it (--medium free: equal air and water limits and every debris
  sphere wholly submerged, whose Eq. 11 row then holds in air by geometry).
- Eq. 6 crossing rule: the piece of every interval fixed from the start.
- Eq. 7: both pieces as rows at tf1.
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
import phase1_model as p1  # noqa: E402
import phase2_model as pm  # noqa: E402
from phase2_ipopt import rk4_function  # noqa: E402

CHANNELS = ("q_max", "r_max", "a_max")


# --------------------------------------------------------------------------
# Symbolic pieces


def height_value(nodes, values, u, first=-1, last=None):
    """Eq. 19 by height, exact over the pieces first..last (-1: first
    value held, u <= 0; n - 1: last value held, u >= 1; i: the segment
    [node i, node i+1), collocation.rs `locate`'s rule, a node belonging
    to the segment on its right). An if_else chain; the result is
    continuous in u. The default covers every piece (exact everywhere)."""
    n = len(nodes)
    last = n - 1 if last is None else last
    expr = fixed_value(nodes, values, u, last)
    for i in reversed(range(first, last)):
        right = 0.0 if i < 0 else nodes[i + 1]
        piece = fixed_value(nodes, values, u, i)
        expr = ca.if_else(u <= right if i < 0 else u < right, piece, expr)
    return expr


def fixed_value(nodes, values, u, seg):
    """Eq. 19 on one fixed piece: seg = -1 (first value held), n - 1
    (last value held) or a segment index i (linear between nodes i, i+1)."""
    n = len(nodes)
    if seg < 0:
        return values[0]
    if seg >= n - 1:
        return values[n - 1]
    w = (u - nodes[seg]) / (nodes[seg + 1] - nodes[seg])
    return values[seg] + (values[seg + 1] - values[seg]) * w


def piece_of(nodes, u):
    """The fixed piece of unit height u: -1, a segment, or n - 1."""
    if u <= 0.0:
        return -1
    if u >= 1.0:
        return len(nodes) - 1
    return pm.locate(nodes, u)[0]


def piece_heights(sc, nodes, seg):
    """The depth interval [z_lo, z_hi] in which piece seg is the one read."""
    span = sc.z_end - sc.z_start
    if seg < 0:
        return -math.inf, sc.z_start
    if seg >= len(nodes) - 1:
        return sc.z_end, math.inf
    return sc.z_start + span * nodes[seg], sc.z_start + span * nodes[seg + 1]


# --------------------------------------------------------------------------
# The NLP of one seed


class LiftedPhase1(LiftedNlp):
    """The lifted NLP of one seed, built around a reference point x_ref
    that fixes the number of steps, the tf1 cell, the medium of every
    moment, the Eq. 6 pieces and (--segments fixed) the height segments."""

    def __init__(self, sc, st, x_ref, segments="exact", medium="fixed", options=None):
        self.sc, self.st = sc, st
        d = sc.points
        nodes = pm.chebyshev_nodes(d)
        lower, upper = np.array(st["lower"], float), np.array(st["upper"], float)
        tf_ref = float(x_ref[3 * d])
        whole, _ = pm.split_final_time(tf_ref, sc.dt)
        self.whole, self.m, self.n_c = whole, whole + 1, 3 * d
        lo = max(whole * sc.dt, lower[-1])
        hi = min((whole + 1) * sc.dt, upper[-1])
        self.tf_box = (lo, hi)
        self.cell = (whole * sc.dt, (whole + 1) * sc.dt)

        if medium == "free" and not medium_free_exact(sc):
            raise ValueError("--medium free needs equal air/water limits and wholly "
                             "submerged debris")
        _, _, ref = p1.simulate(sc, x_ref, record=True)
        self.ref = ref
        m = self.m
        inf = math.inf

        # State bounds per lifted moment j = 1..m (column j - 1).
        zlo, zhi = [-inf] * (m + 1), [inf] * (m + 1)
        vhi = [inf] * (m + 1)

        def cut(j, a, b):
            zlo[j], zhi[j] = max(zlo[j], a), min(zhi[j], b)

        # Medium (Eqs. 2-3, 5, 11): fixed from the reference, or free.
        self.water = [s[2] >= 0.0 for s in ref]
        for j in range(1, m + 1):
            if medium == "fixed":
                if self.water[j]:
                    cut(j, TIGHTEN, inf)
                else:
                    cut(j, -inf, -TIGHTEN)
                lim = sc.uaav_water if self.water[j] else sc.uaav_air
                vhi[j] = lim["v_max"] - TIGHTEN
            else:
                vhi[j] = min(sc.uaav_water["v_max"], sc.uaav_air["v_max"]) - TIGHTEN

        # Control pieces by height: exact, or fixed with heights bounded.
        self.pieces = [piece_of(nodes, sc.unit_height(s[2])) for s in ref[:m]]
        self.window = None
        if segments == "fixed":
            for j in range(1, m):
                a, b = piece_heights(sc, nodes, self.pieces[j])
                cut(j, a, b)
        elif segments.startswith("window"):
            # Exact inside the start's piece +- K; the height bounded to them.
            K = int(segments[6:])
            self.window = [(max(p - K, -1), min(p + K, d - 1)) for p in self.pieces]
            for j in range(1, m):
                a, _ = piece_heights(sc, nodes, self.window[j][0])
                _, b = piece_heights(sc, nodes, self.window[j][1])
                cut(j, a, b)

        # Eq. 6 crossing rule, piece fixed from the reference per interval.
        self.surface = []
        for k in range(m):
            z0, z1 = ref[k][2], ref[k + 1][2]
            if max(min(z0, z1) - sc.z_cri, -max(z0, z1) - sc.z_cri) <= 0.0:
                self.surface.append("speed")
                for j in (k, k + 1):
                    vhi[j] = min(vhi[j], sc.v_cri - TIGHTEN)
            elif max(z0, z1) < -sc.z_cri:
                self.surface.append("above")
                for j in (k, k + 1):
                    cut(j, -inf, -(sc.z_cri + TIGHTEN))
            else:
                self.surface.append("below")
                for j in (k, k + 1):
                    cut(j, sc.z_cri + TIGHTEN, inf)
        # Eq. 7, first piece: z_U(tf1) >= margin.
        cut(m, sc.margin + TIGHTEN, inf)
        if not (zlo[0] <= sc.uaav0[2] <= zhi[0] and sc.uaav0[3] <= vhi[0] + TIGHTEN):
            raise ValueError("a fixed piece excludes the start state")

        C = ca.SX.sym("c", 3 * d)
        tf = ca.SX.sym("tf")
        X = ca.SX.sym("x", 6, m)
        w = ca.vertcat(C, tf, ca.vec(X))
        lbw = list(lower[:3 * d]) + [lo]
        ubw = list(upper[:3 * d]) + [hi]
        for j in range(1, m + 1):
            lbw += [-inf, -inf, zlo[j], TIGHTEN, -inf, -inf]
            ubw += [inf, inf, zhi[j], vhi[j], inf, inf]

        rk4 = rk4_function()
        rows = Rows()
        leq = rows.leq

        def state(j):
            return ca.DM(sc.uaav0) if j == 0 else X[:, j - 1]

        # Defects, with the control read by height at each moment.
        for k in range(m):
            s = state(k)
            u = (s[2] - sc.z_start) / (sc.z_end - sc.z_start)
            ctrl = []
            for c in range(3):
                vals = C[c * d:(c + 1) * d]
                if k == 0:
                    ctrl.append(vals[0])  # the start's height: unit 0
                elif segments == "fixed":
                    ctrl.append(fixed_value(nodes, vals, u, self.pieces[k]))
                elif self.window is not None:
                    ctrl.append(height_value(nodes, vals, u, *self.window[k]))
                else:
                    ctrl.append(height_value(nodes, vals, u))
            h = tf - whole * sc.dt if k == whole else sc.dt
            rows.defect(X[:, k] - rk4(s, ca.vertcat(*ctrl), h))
            # Eqs. 2-3 where the medium's limit is tighter than the box.
            water = self.water[k] if medium == "fixed" else True
            lim = sc.uaav_water if water else sc.uaav_air
            for c, key in enumerate(CHANNELS):
                if lim[key] < upper[c * d] - 1e-15:
                    leq(ctrl[c], lim[key] * (1.0 - TIGHTEN))
                    leq(-ctrl[c], lim[key] * (1.0 - TIGHTEN))

        depth, sx, sy, clear = sc.seabed
        for j in range(1, m + 1):
            p = X[0:3, j - 1]
            # Eq. 12: z - floor + clearance <= 0.
            leq(p[2] - (p[0] * sx + p[1] * sy + depth) + clear, -TIGHTEN)
            # Eq. 11 (squared), under water; in air only with --medium free
            # (wholly submerged spheres: satisfied there by geometry).
            if medium == "free" or self.water[j]:
                for cen, rho in sc.debris:
                    dd = p - ca.DM(cen)
                    leq(-ca.dot(dd, dd), -(rho + TIGHTEN) ** 2)

        # Eq. 7, second piece (squared): |p_U(tf1) - p_A| <= d_com.
        dd = X[0:3, m - 1] - ca.DM(sc.auv0[:3])
        leq(ca.dot(dd, dd), (sc.d_com - TIGHTEN) ** 2)

        self.lbw, self.ubw = np.array(lbw), np.array(ubw)
        nlp = {"x": w, "f": tf, "g": self.set_rows(rows)}
        self.build_solver("phase1", nlp, options)

    def guess_same(self, x):
        """Initialisation "same": controls and tf1 of x, lifted states
        from simulating it (the Rust refinement's start)."""
        x = np.asarray(x, float)
        _, _, traj = p1.simulate(self.sc, x, record=True)
        if len(traj) - 1 != self.m:
            raise ValueError("start has another number of steps")
        return np.concatenate([x, np.ravel(np.array(traj[1:]), order="C")])

    def medium_pattern(self):
        """The media of moments 0..m, run-length coded: e.g. a12w7."""
        out, prev, n = [], None, 0
        for wet in self.water:
            if wet != prev and prev is not None:
                out.append(("w" if prev else "a") + str(n))
                n = 0
            prev, n = wet, n + 1
        out.append(("w" if prev else "a") + str(n))
        return "".join(out)


def medium_free_exact(sc):
    """Whether no row depends on the medium: equal air and water limits
    (Eqs. 2-3, 5) and every debris sphere wholly submerged (Eq. 11)."""
    same = all(sc.uaav_air[k] == sc.uaav_water[k] for k in CHANNELS + ("v_max",))
    return same and all(sc.wholly_submerged)


SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def solve_seed(sc, st, args, options):
    """One seed: the start's cell, then (--cells descend) the next lower
    cells while the result ends on its cell's lower edge; the last
    successful and numpy-feasible result is kept. Returns a dict."""
    x_ref = np.array(st["x_pso"], float)
    total_solve = total_build = 0.0
    iters = 0
    cells = 0
    best = None
    first = None
    while True:
        t0 = time.perf_counter()
        try:
            nlp = LiftedPhase1(sc, st, x_ref, args.segments, args.medium, options)
        except ValueError as e:
            if first is None:
                raise
            print(f"  seed {st['seed']}: stop descending: {e}")
            break
        total_build += time.perf_counter() - t0
        x, status, it, wall = nlp.solve(nlp.guess_same(x_ref))
        total_solve += wall
        iters += it
        cells += 1
        tf, rows, _ = p1.simulate(sc, x)
        ok, viol, fam = p1.verdict(rows)
        res = dict(x=x, status=status, tf=tf, ok=ok, viol=viol, fam=fam, nlp=nlp)
        if first is None:
            first = res
        if status in SUCCESS and ok:
            best = res
        at_edge = abs(tf - nlp.cell[0]) < 1e-6 and nlp.tf_box[0] == nlp.cell[0]
        if args.cells != "descend" or not (status in SUCCESS and ok and at_edge) \
                or nlp.whole == 0:
            break
        x_ref = x.copy()
        x_ref[-1] = nlp.cell[0]  # the same point, whole - 1 steps (split_final_time)
    out = best or first
    out.update(solve=total_solve, build=total_build, iters=iters, cells=cells,
               nlp0=first["nlp"])
    return out


def main():
    ap = parser(__doc__, "phase-1 starts JSON from the Rust exporter")
    ap.add_argument("--segments", default="fixed",
                    help="fixed (default), exact, or windowK (exact over the start's "
                         "piece +- K, heights bounded to them)")
    ap.add_argument("--medium", choices=["fixed", "free"], default="fixed")
    ap.add_argument("--cells", choices=["start", "descend"], default="start")
    a = ap.parse_args()

    sc = p1.Scenario1(a.scenario)
    options = ipopt_options(a.ipopt)
    data = p1.load_starts(a.starts)
    by_seed = {s["seed"]: s for s in data["seeds"]}
    seeds = parse_seeds(a.seeds, list(by_seed))
    stem = os.path.join(a.out, f"ipopt1_{sc.name}_same{a.tag}")
    print(f"{sc.name}, init same, segments {a.segments}, medium {a.medium}, cells {a.cells}, "
          f"options {options}; tighten {TIGHTEN}")
    with open(stem + ".csv", "w", newline="") as fc, open(stem + ".txt", "w") as ft:
        out = csv.writer(fc)
        out.writerow(["seed", "status", "iterations", "solve_wall_s", "build_wall_s", "tf1",
                      "tf1_lo", "tf1_hi", "edge", "cells", "numpy_feasible",
                      "numpy_max_violation", "numpy_family", "steps", "medium",
                      "segments", "surface_pieces", "tf1_ours", "tf1_pso"])
        for seed in seeds:
            st = by_seed[seed]
            r = solve_seed(sc, st, a, options)
            nlp, nlp0 = r["nlp"], r["nlp0"]
            lo, hi = nlp.tf_box
            tf = r["tf"]
            edge = edge_of(tf, nlp.tf_box, nlp.cell)
            segs = a.segments if a.segments != "fixed" else ",".join(map(str, nlp.pieces))
            sp = {p: nlp.surface.count(p) for p in ("above", "speed", "below")}
            surface = f"above{sp['above']}/speed{sp['speed']}/below{sp['below']}"
            out.writerow([seed, r["status"], r["iters"], f"{r['solve']:.6f}",
                          f"{r['build']:.6f}", repr(float(tf)), repr(float(lo)),
                          repr(float(hi)), edge, r["cells"], r["ok"], repr(float(r["viol"])),
                          r["fam"], nlp.m, nlp.medium_pattern(), segs, surface,
                          st["objective_ours"], st["objective_pso"]])
            fc.flush()
            ft.write(" ".join([str(seed)] + [repr(float(v)) for v in r["x"]]) + "\n")
            ft.flush()
            print(f"seed {seed:3d} {r['status']:28s} it {r['iters']:4d} solve {r['solve']:7.3f}s "
                  f"build {r['build']:6.3f}s tf1 {tf:.6f} [{lo:.0f},{hi:.0f}]"
                  f"{' ' + edge if edge else ''} cells {r['cells']} ours {st['objective_ours']:.6f} "
                  f"numpy {'ok' if r['ok'] else 'VIOL ' + r['fam'] + ' %.2e' % r['viol']} "
                  f"{nlp0.medium_pattern()} {surface}", flush=True)


if __name__ == "__main__":
    main()
