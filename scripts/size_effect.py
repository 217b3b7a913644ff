"""The size effect of muscle mass, from OUT/size.h5 (the sweep of
examples/sweeps/muscle-mass-size.toml) and OUT/root_f{f}_eps{eps0}.json (`workloop simulate
examples/root.toml --json` at the same f and eps0): writes OUT/size_effect.md (P* per muscle
and lambda, N = 8 with N = 16 in parentheses, marks for runs that are not steady or failed)
and OUT/size_effect.{png,svg} (P* against lambda, one colour per muscle; N = 8 solid, N = 16
dashed, the root model dotted; open circles: not steady, the residual stalled; crosses: no
periodic orbit)."""
import json
import sys
from pathlib import Path

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

out = Path(sys.argv[1])
with h5py.File(out / "size.h5", "r") as h:
    r = h["runs"]
    f = r["excitation.frequency"][()]
    eps0 = r["muscle.strain_rate_max"][()]
    lam = r["scaling.lambda"][()]
    n = r["model.muscle_mass.segments"][()]
    p = r["p_star"][()]
    residual = r["residual"][()]
    status = [s.decode() if isinstance(s, bytes) else str(s) for s in r["status"][()]]

muscles = [(0.5, 5.0), (1.0, 5.0), (1.0, 10.0), (2.0, 10.0)]
lambdas = sorted(set(lam.tolist()))
segments = sorted(set(n.tolist()))


def root(fm, em):
    d = json.loads((out / f"root_f{fm:g}_eps{em:g}.json").read_text())
    return d["p_star"]


def cell(i):
    """P* to 3 decimals (W/kg), a dagger when the run stalled near the steady tolerance
    (residual below 1e-6), an asterisk when it has no periodic orbit, 'failed' for a failure."""
    if status[i] == "failed" or not np.isfinite(p[i]):
        return "failed"
    mark = ""
    if status[i] == "not_steady":
        mark = "†" if residual[i] < 1e-6 else "*"
    return f"{p[i]:.3f}{mark}"


def index(fm, em, lm, nm):
    k = np.flatnonzero((f == fm) & (eps0 == em) & (lam == lm) & (n == nm))
    return int(k[0])


lines = [
    "| f (Hz) | eps0 (1/s) | no mass | " + " | ".join(f"lambda = {lm:g}" for lm in lambdas) + " |",
    "| " + " | ".join(["---"] * (3 + len(lambdas))) + " |",
]
for fm, em in muscles:
    cells = [f"{fm:g}", f"{em:g}", f"{root(fm, em):.3f}"]
    for lm in lambdas:
        a, b = (cell(index(fm, em, lm, nm)) for nm in segments[:2])
        cells.append(f"{a} ({b})")
    lines.append("| " + " | ".join(cells) + " |")
lines.append("")
lines.append(f"P* in W/kg with N = {segments[0]} segments and, in parentheses, N = {segments[1]};"
             " † not steady, residual stalled below 1e-6; * not steady, no periodic orbit;"
             " failed: the run stopped with an error (in the sweep file's runs/error).")
(out / "size_effect.md").write_text("\n".join(lines) + "\n")
print("\n".join(lines))

fig, ax = plt.subplots(figsize=(4.5, 3.2), dpi=300, constrained_layout=True)
for c, (fm, em) in enumerate(muscles):
    colour = f"C{c}"
    ax.axhline(root(fm, em), color=colour, lw=0.8, ls=":")
    for nm, ls in zip(segments[:2], ["-", "--"]):
        ks = [index(fm, em, lm, nm) for lm in lambdas]
        ok = [k for k in ks if status[k] != "failed" and np.isfinite(p[k])]
        label = f"f = {fm:g} Hz, ε̇₀ = {em:g} s⁻¹" if nm == segments[0] else None
        ax.plot(lam[ok], p[ok], ls=ls, color=colour, lw=1.2, label=label)
        steady = [k for k in ok if status[k] == "ok"]
        stalled = [k for k in ok if status[k] != "ok" and residual[k] < 1e-6]
        irregular = [k for k in ok if status[k] != "ok" and not residual[k] < 1e-6]
        ax.plot(lam[steady], p[steady], "o", color=colour, ms=3)
        ax.plot(lam[stalled], p[stalled], "o", mfc="white", color=colour, ms=3.5)
        ax.plot(lam[irregular], p[irregular], "x", color=colour, ms=4.5)
ax.set_xscale("log")
ax.set_xlabel("geometric scale λ (l0 = λ · 0.02 m)")
ax.set_ylabel("P* (W kg⁻¹), u_max = 1")
ax.set_title(f"N = {segments[0]} segments solid, {segments[1]} dashed, no mass dotted\n"
             "open: residual stalled above steady_tol; ×: no periodic orbit", fontsize=7)
ax.legend(fontsize=6.5, labelspacing=0.3, frameon=False, loc="center left", bbox_to_anchor=(0.0, 0.545))
for ext in ("png", "svg"):
    fig.savefig(out / f"size_effect.{ext}")
