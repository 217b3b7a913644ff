"""What the peers in this directory share, written from the README, not from the Rust code:
the composite cubic Bezier curves (y(x) by bisection-safeguarded Newton on x(t) = x in the
segment that holds x, the curve's end rules beyond its ends), and the cycles integrated
phase by phase with scipy's Radau, the work as the last state. Exits 3 without scipy (the
Rust test fails on a non-zero exit)."""
import json
import os
import sys

try:
    import numpy as np
    from scipy.integrate import solve_ivp
except ImportError as e:
    print(f"{os.path.basename(sys.argv[0])}: {e} (install python3-scipy)", file=sys.stderr)
    sys.exit(3)


class Curve:
    """y(x) from a composite cubic Bezier curve given by 3n+1 control points."""

    def __init__(self, spec):
        pts = spec["points"]
        self.segs = [pts[i:i + 4] for i in range(0, len(pts) - 1, 3)]
        self.left, self.right = spec["left"], spec["right"]
        self.x_lo, self.y_lo = pts[0]
        self.x_hi, self.y_hi = pts[-1]
        self.ls = (pts[1][1] - pts[0][1]) / (pts[1][0] - pts[0][0])
        self.rs = (pts[-1][1] - pts[-2][1]) / (pts[-1][0] - pts[-2][0])
        self.ends = [s[3][0] for s in self.segs]

    @staticmethod
    def _bez(p0, p1, p2, p3, t):
        s = 1.0 - t
        return s * s * s * p0 + 3 * s * s * t * p1 + 3 * s * t * t * p2 + t * t * t * p3

    @staticmethod
    def _dbez(p0, p1, p2, p3, t):
        s = 1.0 - t
        return 3 * s * s * (p1 - p0) + 6 * s * t * (p2 - p1) + 3 * t * t * (p3 - p2)

    def __call__(self, x):
        if x < self.x_lo:
            return self.y_lo if self.left == "Constant" else self.y_lo + self.ls * (x - self.x_lo)
        if x > self.x_hi:
            return self.y_hi if self.right == "Constant" else self.y_hi + self.rs * (x - self.x_hi)
        k = 0
        while k + 1 < len(self.ends) and x > self.ends[k]:
            k += 1
        (x0, y0), (x1, y1), (x2, y2), (x3, y3) = self.segs[k]
        lo, hi = 0.0, 1.0
        t = (x - x0) / (x3 - x0)
        for _ in range(100):
            f = self._bez(x0, x1, x2, x3, t) - x
            if f == 0.0:
                break
            if f > 0:
                hi = t
            else:
                lo = t
            d = self._dbez(x0, x1, x2, x3, t)
            tn = t - f / d if d > 0 else 0.5 * (lo + hi)
            if not (lo < tn < hi):
                tn = 0.5 * (lo + hi)
            if abs(tn - t) < 1e-16:
                t = tn
                break
            t = tn
        return self._bez(y0, y1, y2, y3, t)


def curves(p):
    """The spec's curves FA, FP, FV."""
    return Curve(p["fa"]), Curve(p["fp"]), Curve(p["fv"])


def root_quantities(p):
    """The root model's quantities in the spec: f0, l0, v_scale, l_tot, m, k, b, x0, tau_act,
    beta (the muscle, the oscillator, the activation; see the README's "The model as
    solved")."""
    return tuple(p[k] for k in ("f0", "l0", "v_scale", "l_tot", "m", "k", "b", "x0",
                                "tau_act", "beta"))


def run_cycles(rhs, y, scale, p):
    """p["cycles"] cycles of the square wave from the state y (its last component the work),
    each phase integrated on its own (an edge is never stepped across) by p["method"]
    (default Radau) at rtol p["rtol"] (default 1e-11) and atol rtol * scale, rhs(u) the
    right-hand side at excitation u. Writes the answer: the work of each cycle, the last
    one's P* = f W / m_m, and the end state without the work."""
    freq, duty, u_max = p["frequency"], p["duty"], p["u_max"]
    period = 1.0 / freq
    rtol = p.get("rtol", 1e-11)
    method = p.get("method", "Radau")
    works = []
    for n in range(p["cycles"]):
        w_start = y[-1]
        for (t_a, t_b, u) in ((0.0, duty * period, u_max), (duty * period, period, 0.0)):
            y = piece(rhs(u), n * period + t_a, n * period + t_b, y, method, rtol, scale)
        works.append(y[-1] - w_start)
    answer(works, freq, p, y)


def piece(f, t_a, t_b, y, method, rtol, scale):
    """The state at t_b from y at t_a under f(t, y), integrated on its own by `method` at
    rtol and atol rtol * scale; exits 4 if the integration fails."""
    sol = solve_ivp(f, (t_a, t_b), y, method=method, rtol=rtol, atol=rtol * np.asarray(scale))
    if not sol.success:
        print(f"{os.path.basename(sys.argv[0])}: {sol.message}", file=sys.stderr)
        sys.exit(4)
    return list(sol.y[:, -1])


def answer(works, freq, p, y):
    """Writes the answer: the work of each cycle, the last one's P* = f W / m_m, and the end
    state y without its last component (the work)."""
    json.dump({"work": works[-1], "works": works,
               "p_star": freq * works[-1] / p["muscle_mass"], "state_end": y[:-1]}, sys.stdout)
