#!/usr/bin/python3
"""Independent peer of the "active_titin" formulation (src/model/active_titin.rs).

Reads one JSON object on stdin (the root model's quantities, the three curves' control
points and end rules, the titin's coefficients, the initial state, the excitation and the
number of cycles), integrates the same equations with scipy's Radau at tight tolerances,
phase by phase, with the work W as a fifth state, and prints one JSON object: the work of the
last cycle, P* = f W / m_m, and the state at the end.

Written from the equations in the README ("Formulation active_titin"), not from the Rust
code:

    lh = (l_tot - x) / l0, vh = -xdot / v_scale
    f1 = phi FP(z), f2 = phi FP((lh - q z) / (1 - q))
    uA = 1 - exp(-(a / A0)^2), uS = 1/2 + 1/2 tanh((lh - lh_s) / (2 R)), lh_s = FP's first x
    z' = 2 (f2 - f1) / (q (uA uS beta_A + beta_P))
    F = F0 (a FA FV + (1 - phi) FP(lh) + f2)
    a' = (u - a (beta + u (1 - beta))) / tau_act, x'' = (F - k (x - x0) - b x') / m
"""
import json
import math
import sys

import peerlib  # tests/peers/peerlib.py, beside this script (exits 3 without scipy)


def main():
    p = json.load(sys.stdin)
    fa, fp, fv = peerlib.curves(p)
    f0, l0, vs, l_tot, m, k, b, x0, tau, beta = peerlib.root_quantities(p)
    phi, q = p["titin_fraction"], p["proximal_fraction"]
    beta_a, beta_p, a0 = p["beta_active"], p["beta_passive"], p["bond_activation"]
    radius = 0.01
    slack = p["fp"]["points"][0][0]

    def rhs(u):
        def f(t, y):
            a, x, xd, z = y[0], y[1], y[2], y[3]
            lh = (l_tot - x) / l0
            f1 = phi * fp(z)
            f2 = phi * fp((lh - q * z) / (1.0 - q))
            ua = 1.0 - math.exp(-(a / a0) ** 2)
            us = 0.5 + 0.5 * math.tanh((lh - slack) / (2.0 * radius))
            force = f0 * (a * fa(lh) * fv(-xd / vs) + (1.0 - phi) * fp(lh) + f2)
            return [(u - a * (beta + u * (1 - beta))) / tau, xd,
                    (force - k * (x - x0) - b * xd) / m,
                    2.0 * (f2 - f1) / (q * (ua * us * beta_a + beta_p)),
                    force * xd]
        return f

    peerlib.run_cycles(rhs, list(p["y0"]) + [0.0], [1.0, l0, vs, 1.0, f0 * l0], p)


if __name__ == "__main__":
    main()
