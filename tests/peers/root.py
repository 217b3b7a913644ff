#!/usr/bin/python3
"""Independent peer of the root model (src/model/system.rs), the paper's muscle on its
critically damped oscillator.

Reads one JSON object on stdin (the derived quantities, the three curves' control points and
end rules, the initial state, the excitation and the number of cycles), integrates the
equations with scipy's Radau at tight tolerances, phase by phase (the excitation's edges are
never stepped across), with the work W as a fourth state, and prints one JSON object: the
work of each cycle, the last one's P* = f W / m_m, and the state at the end.

Written from the README's "The model as solved" (the paper's Eqs 2-4, 8 and 9), not from
the Rust code; the curves are evaluated by peerlib's own Bezier code:

    l_m = l_tot - x, lh = l_m / l0, vh = -xdot / (l0 eps0)
    F_m = F0 (a FA(lh) FV(vh) + FP(lh))
    a' = (u - a (beta + u (1 - beta))) / tau_act
    m x'' = F_m - k (x - x0) - b x'
    W' = F_m x'
"""
import json
import sys

import peerlib  # tests/peers/peerlib.py, beside this script (exits 3 without scipy)


def main():
    p = json.load(sys.stdin)
    fa, fp, fv = peerlib.curves(p)
    f0, l0, vs, l_tot, m, k, b, x0, tau, beta = peerlib.root_quantities(p)

    def rhs(u):
        def f(t, y):
            a, x, xd = y[0], y[1], y[2]
            lh, vh = (l_tot - x) / l0, -xd / vs
            force = f0 * (a * fa(lh) * fv(vh) + fp(lh))
            return [
                (u - a * (beta + u * (1.0 - beta))) / tau,
                xd,
                (force - k * (x - x0) - b * xd) / m,
                force * xd,
            ]
        return f

    scale = [1.0, l0, vs, f0 * l0]
    peerlib.run_cycles(rhs, list(p["y0"]) + [0.0], scale, p)


if __name__ == "__main__":
    main()
