"""docs/optimality_gap_vs_attitude.png from the runs.csv of the two 10,000-run campaigns of docs/results.md
(flat10k/ and opt10k/, run with --optimality); needs numpy, pandas, matplotlib."""
import math
import numpy as np
import pandas as pd
import matplotlib
matplotlib.use("Agg")
from matplotlib.figure import Figure
# Attitude of the minimum-time start of the nominal periselenium (model §12): u = -lambda_v(0),
# lambda_v(0) at angle 1.50354 rad from r_hat (tests/data/optimal_phase_a.json), psi - xi = atan2(u_t, u_r).
phi = 1.5035424909691761
psi_opt0 = math.degrees(math.atan2(-math.sin(phi), -math.cos(phi)))
fig = Figure(figsize=(8, 5), layout="constrained")
ax = fig.subplots()
for d, label in [("flat10k", "flat law (the paper)"), ("opt10k", "optimal law")]:
    df = pd.read_csv(f"{d}/runs.csv")
    err = np.degrees(df["psi0"] - df["xi0"]) - psi_opt0
    ax.scatter(err, 100 * df["optimality_gap"], s=2, alpha=0.4, label=f"{label}, mean {100*df['optimality_gap'].mean():.3f}%")
ax.set_xlabel(r"initial attitude error $\psi_0 - \psi^*_0$ (deg; $\psi^*_0 - \xi_0$ = %.2f deg)" % psi_opt0)
ax.set_ylabel("optimality gap of phase (a) (%)")
ax.set_title("Phase (a) optimality gap vs initial attitude error, 10,000 runs of seed 1")
ax.legend(markerscale=5)
fig.savefig("docs/optimality_gap_vs_attitude.png", dpi=90)
print("ok", psi_opt0)
