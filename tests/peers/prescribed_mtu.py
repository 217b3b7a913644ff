#!/usr/bin/python3
"""Independent peer of the "prescribed_mtu" formulation with a sawtooth drive
(src/model/prescribed_mtu.rs).

Reads one JSON object on stdin (the muscle's quantities, the three curves' control points
and end rules, the tendon, the drive, the excitation, the initial activation and fibre
length, the number of cycles), integrates the same equations with scipy's Radau at tight
tolerances, and prints one JSON object: the work of each cycle, the last one's P* = f W / m_m,
and the end state [a, l_m].

Written from the README ("Formulation prescribed_mtu" and "Formulation prescribed_length"),
not from the Rust code, and unlike it: the time is the clock (q = f t + phi exactly, no
(c, s) states), every piece between an excitation edge and a sawtooth corner is integrated
on its own (no root finding: Radau steps through the fibre's curve breakpoints under error
control), and the fibre velocity is the root of h(vh) by scipy.optimize.brentq.

    q = f t + phi; with hh = (1 - sigma)/2 and q taken in [-hh, 1 - hh):
    lh_d(q) = L + X q/hh for q < hh, else L + X (1 - 2 (q - hh)/sigma)
    l_mtu = l_s + l0 lh_d(q),  v_mtu = l0 f dlh_d/dq,  lt = (l_mtu - l_m)/l_s
    fT(lt) = 0.2 exp(kT (lt - 1)) - 0.2
    h(vh) = a FA FV(vh) + FP + beta_T vh - fT - beta_T v_mtu / v_scale = 0
    F = F0 (fT + beta_T (v_mtu / v_scale - vh))
    a' = (u - a (beta + u (1 - beta))) / tau_act,  l_m' = v_scale vh,  W' = -F v_mtu
"""
import json
import math
import sys

import peerlib  # tests/peers/peerlib.py, beside this script (exits 3 without scipy)

import numpy as np
from scipy.optimize import brentq


def main():
    p = json.load(sys.stdin)
    fa, fp, fv = peerlib.curves(p)
    f0, l0, vs = p["f0"], p["l0"], p["v_scale"]
    tau, beta = p["tau_act"], p["beta"]
    l_s, kt, bt = p["l_s"], p["k_t"], p["damping"]
    big_l, x_amp, phi, sigma = p["mean_length"], p["amplitude"], p["phase"], p["sigma"]
    freq, duty, u_max = p["frequency"], p["duty"], p["u_max"]
    period = 1.0 / freq
    hh = (1.0 - sigma) / 2.0
    fv_lo = min(q[1] for q in p["fv"]["points"])
    fv_hi = max(q[1] for q in p["fv"]["points"])

    def drive(t, lengthening):
        """lh_d and dlh_d/dt at time t, on the piece `lengthening` (the piece's own branch,
        so that a piece's end is evaluated on its side of the corner)."""
        q = freq * t + phi
        q -= math.floor(q + hh)  # into [-hh, 1 - hh)
        if lengthening:
            if q > 1.0 - 2 * hh:  # the next lengthening's start, by rounding
                q -= 1.0
            return big_l + x_amp * q / hh, freq * x_amp / hh
        if q < 0.0:
            q += 1.0
        return big_l + x_amp * (1.0 - 2.0 * (q - hh) / sigma), -2.0 * freq * x_amp / sigma

    def rhs(u, lengthening):
        def f(t, y):
            a, l_m = y[0], y[1]
            lh_d, dlh = drive(t, lengthening)
            l_mtu = l_s + l0 * lh_d
            v_mtu = l0 * dlh
            lh = l_m / l0
            lt = (l_mtu - l_m) / l_s
            ft = 0.2 * math.exp(kt * (lt - 1.0)) - 0.2
            afa = a * fa(lh)
            r = ft - fp(lh) + bt * v_mtu / vs
            c = (afa * fv_lo, afa * fv_hi)
            lo, hi = (r - max(c)) / bt, (r - min(c)) / bt
            h = lambda w: afa * fv(w) + bt * w - r
            if hi - lo < 1e-300:
                w = lo
            else:
                w = brentq(h, lo - 1e-12 * (1 + abs(lo)), hi + 1e-12 * (1 + abs(hi)),
                           xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
            force = f0 * (ft + bt * (v_mtu / vs - w))
            return [(u - a * (beta + u * (1 - beta))) / tau, vs * w, -force * v_mtu]
        return f

    # The corners within one period: the longest length (q = hh, shortening starts) and the
    # shortest (q = hh + sigma, lengthening starts), as times in [0, T).
    corners = sorted(((qc - phi) % 1.0) * period for qc in (hh, hh + sigma))
    rtol = p.get("rtol", 1e-11)
    scale = np.array([1.0, l0, f0 * l0])
    y = [p["a0"], p["l_m0"], 0.0]
    works = []
    for n in range(p["cycles"]):
        w_start = y[-1]
        cuts = sorted(set([0.0, duty * period, period] + corners))
        for t_a, t_b in zip(cuts[:-1], cuts[1:]):
            if t_b - t_a <= 1e-15 * period:
                continue
            u = u_max if t_a < duty * period else 0.0
            mid = n * period + 0.5 * (t_a + t_b)
            q_mid = freq * mid + phi
            q_mid -= math.floor(q_mid + hh)
            y = peerlib.piece(rhs(u, q_mid < hh), n * period + t_a, n * period + t_b, y,
                              "Radau", rtol, scale)
        works.append(y[-1] - w_start)
    peerlib.answer(works, freq, p, y)


if __name__ == "__main__":
    main()
