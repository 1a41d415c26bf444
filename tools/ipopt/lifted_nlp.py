"""What the two lifted IPOPT models share: IPOPT's options and the timed
solve. Each model builds its variables w, bounds lbw/ubw, rows g with
lbg/ubg, and keeps the first `n_c + 1` entries of w (the collocated
controls and the final time) as the decision vector."""

import argparse
import os
import time

# One thread for IPOPT's linear algebra, before CasADi loads it.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
             "MUMPS_NUM_THREADS", "GOTO_NUM_THREADS"):
    os.environ[_var] = "1"

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

TIGHTEN = 2e-6  # every inequality row tightened by this (its own unit)

# IPOPT with MUMPS, quiet; tight tolerances so that an "acceptable" exit
# cannot return a point outside the 2e-6 tightening; IPOPT relaxes bounds
# by bound_relax_factor, so the result is projected back into the box.
IPOPT_OPTIONS = {
    "print_time": False,
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.linear_solver": "mumps",
    "ipopt.tol": 1e-8,
    "ipopt.constr_viol_tol": 1e-8,
    "ipopt.acceptable_constr_viol_tol": 1e-8,
    "ipopt.max_iter": 3000,
    "ipopt.honor_original_bounds": "yes",
}


class Rows:
    """The NLP's rows g with their bounds lbg ≤ g ≤ ubg."""

    def __init__(self):
        self.g, self.lbg, self.ubg = [], [], []

    def between(self, expr, lower, upper):
        self.g.append(expr)
        self.lbg.append(lower)
        self.ubg.append(upper)

    def leq(self, expr, bound):
        """expr ≤ bound."""
        self.between(expr, -ca.inf, bound)

    def defect(self, expr):
        """A 6-state RK4 defect, = 0."""
        self.g.append(expr)
        self.lbg += [0.0] * 6
        self.ubg += [0.0] * 6


class LiftedNlp:
    """A lifted NLP solved by IPOPT (see the module doc)."""

    def set_rows(self, rows):
        """Keeps the bounds of `rows`; returns g for the NLP."""
        self.lbg, self.ubg = np.array(rows.lbg), np.array(rows.ubg)
        return ca.vertcat(*rows.g)

    def build_solver(self, name, nlp, options=None):
        """IPOPT on `nlp` with IPOPT_OPTIONS, then `options` (IPOPT's own
        names, without the "ipopt." prefix)."""
        opts = dict(IPOPT_OPTIONS)
        opts.update({"ipopt." + k: v for k, v in (options or {}).items()})
        self.solver = ca.nlpsol(name, "ipopt", nlp, opts)

    def solve(self, w0):
        """Runs IPOPT from w0; returns (decision vector, status,
        iterations, wall time of the solve call alone)."""
        w0 = np.clip(w0, self.lbw, self.ubw)
        t0 = time.perf_counter()
        r = self.solver(x0=w0, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
        wall = time.perf_counter() - t0
        stats = self.solver.stats()
        w = np.array(r["x"]).ravel()
        return w[:self.n_c + 1], stats["return_status"], stats["iter_count"], wall


# --------------------------------------------------------------------------
# Command line pieces of both tools


def parser(doc, starts_help):
    """The command line both tools share: the starts file and the scenario,
    then --seeds, --ipopt, --tag and --out."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("starts", help=starts_help)
    ap.add_argument("scenario", help="scenario TOML")
    ap.add_argument("--seeds", help="e.g. 0-29 or 0,3,5")
    ap.add_argument("--ipopt", action="append", default=[], metavar="KEY=VALUE",
                    help="extra IPOPT option (repeatable)")
    ap.add_argument("--tag", default="", help="suffix of the output file names")
    ap.add_argument("--out", default=".", help="output directory")
    return ap


def ipopt_options(pairs):
    """`KEY=VALUE` strings as IPOPT options, numbers parsed as such."""
    options = {}
    for kv in pairs:
        k, v = kv.split("=", 1)
        for conv in (int, float):
            try:
                v = conv(v)
                break
            except ValueError:
                pass
        options[k] = v
    return options


def parse_seeds(text, available):
    """`0-29` or `0,3,5` (None: all) among the available seeds."""
    if text is None:
        return available
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += range(int(a), int(b) + 1)
        else:
            out.append(int(part))
    return [s for s in out if s in available]


def edge_of(t, box, cell):
    """Which edge of the final time's box `t` ended on, if any: the Δt
    cell's (`cell_lo`/`cell_hi`) or the scenario box's (`box_lo`/`box_hi`)."""
    lo, hi = box
    if abs(t - lo) < 1e-6:
        return "cell_lo" if abs(lo - cell[0]) < 1e-12 else "box_lo"
    if abs(t - hi) < 1e-6:
        return "cell_hi" if abs(hi - cell[1]) < 1e-12 else "box_hi"
    return ""
