"""AUTO-07p's special points of the forced Duffing oscillator's periodic orbits, for
tests/continuation.rs, in a directory holding duffing.f90. Starts from the exact orbit at
F = 0 (at rest, with the clock) and

    python3 duffing_auto.py frequency FORCE W_LO W_HI

continues it in F to FORCE (at w = W_LO), then in w from W_LO to W_HI with fold detection,
printing one line per fold, `LP <w>`;

    python3 duffing_auto.py force F_HI

continues it in F from 0 to F_HI (at the file's w) with fold, period-doubling and torus
detection, printing `LP <F>`, `PD <F>` and `TR <F>` lines in the order found.
"""
import os
import sys

os.environ.setdefault("AUTO_DIR", "/usr/lib/auto-07p")
sys.path.insert(0, os.path.join(os.environ["AUTO_DIR"], "python"))
import numpy  # noqa: E402

# AUTO-07p 0.9.2's Python layer names numpy.bool, an alias NumPy 1.24 removed.
if not hasattr(numpy, "bool"):
    numpy.bool = bool
import auto  # noqa: E402  (AUTO-07p's own Python interface)

common = dict(e="duffing", NDIM=4, IPS=2, NTST=50, NCOL=4, IAD=3, ISP=2, ISW=1, NMX=5000,
              NPR=1000, EPSL=1e-10, EPSU=1e-10, EPSS=1e-10, ITMX=20, NWTN=8, ITNW=12, JAC=0,
              IPLT=0, NBC=0, NINT=0)
mode = sys.argv[1]
if mode == "frequency":
    force, w_lo, w_hi = (float(a) for a in sys.argv[2:5])
    to_force = auto.run(ICP=[2, 11], ILP=0, DS=0.01, DSMIN=1e-6, DSMAX=0.05,
                        UZSTOP={2: force}, **common)
    start = to_force("UZ1")
    in_w = auto.run(start, ICP=[1, 11], ILP=1, DS=0.005, DSMIN=1e-7, DSMAX=0.02,
                    UZSTOP={1: [w_lo - 0.1, w_hi]}, **common)
    for lp in in_w("LP"):
        print("LP", repr(lp["PAR(1)"]))
elif mode == "force":
    f_hi = float(sys.argv[2])
    common["NTST"] = 80
    in_f = auto.run(ICP=[2, 11], ILP=1, DS=0.002, DSMIN=1e-7, DSMAX=0.01,
                    UZSTOP={2: f_hi}, **common)
    for p in in_f():
        if p["TY name"] in ("LP", "PD", "TR"):
            print(p["TY name"], repr(p["PAR(2)"]))
else:
    sys.exit("mode must be frequency or force")
