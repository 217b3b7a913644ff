"""Table 3 for every formulation, side by side: reads OUT/NAME.json (`workloop table3 --json`)
and OUT/NAME/table3.h5 for each NAME given, writes OUT/comparison.md (P* per row and
formulation, W/kg) and OUT/comparison.{png,svg} (P* per row; the work loops of the row
f = 1 Hz, eps0 = 10 1/s, u_max = 1, lambda = 1)."""
import json
import sys
from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

out = Path(sys.argv[1])
names = sys.argv[2:]
rows = {n: json.loads((out / f"{n}.json").read_text()) for n in names}
first = rows[names[0]]

lines = [
    "| f (Hz) | eps0 (1/s) | u_max | lambda | paper | " + " | ".join(f"`{n}`" for n in names) + " |",
    "| " + " | ".join(["---"] * (5 + len(names))) + " |",
]
for i, r in enumerate(first):
    cells = [f"{r['excitation.frequency']:g}", f"{r['muscle.strain_rate_max']:g}",
             f"{r['excitation.u_max']:g}", f"{r['scaling.lambda']:g}",
             f"{r['paper_p_star']:.2f}"]
    cells += [f"{rows[n][i]['p_star']:.4g}" + ("" if rows[n][i]["steady"] else " (not steady)")
              for n in names]
    lines.append("| " + " | ".join(cells) + " |")
lines.append("")
lines.append("P* in W/kg; \"(not steady)\": the run's last cycle after solver.max_cycles.")
(out / "comparison.md").write_text("\n".join(lines) + "\n")
print("\n".join(lines))

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(7.0, 3.0), dpi=300, constrained_layout=True)
width = 0.8 / len(names)
for k, n in enumerate(names):
    ps = [r["p_star"] for r in rows[n]]
    ax1.bar([i + (k - (len(names) - 1) / 2) * width for i in range(len(ps))], ps, width,
            label=n.replace("_", " "))
ax1.set_yscale("log")
ax1.set_xticks(range(len(first)))
ax1.set_xticklabels([str(i + 1) for i in range(len(first))], fontsize=6)
ax1.set_xlabel("Table 3 run")
ax1.set_ylabel(r"$P^*$ (W kg$^{-1}$)")
ax1.legend(fontsize=6, frameon=False)
ax1.set_title("A", loc="left", fontweight="bold")
pick = next(i for i, r in enumerate(first)
            if r["excitation.frequency"] == 1.0 and r["muscle.strain_rate_max"] == 10.0
            and r["excitation.u_max"] == 1.0 and r["scaling.lambda"] == 1.0)
for n in names:
    with h5py.File(out / n / "table3.h5", "r") as f:
        g = f[f"runs/run_{pick:02d}/steady_cycle"]
        x = g["lh_mtu"][:] if "lh_mtu" in g else g["lh"][:]
        y = g["F_norm"][:]
    ax2.plot(list(x) + [x[0]], list(y) + [y[0]], lw=1.0, label=n.replace("_", " "))
ax2.set_xlabel(r"$\hat l$ (muscle or muscle-tendon length / $l_0$)")
ax2.set_ylabel(r"$F/F_0$")
ax2.set_title("B", loc="left", fontweight="bold")
for ext in ("png", "svg"):
    fig.savefig(out / f"comparison.{ext}")
