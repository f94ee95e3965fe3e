"""Newmark against generalized-alpha on the paper's example: C1's y and z loads
around the collision at 0 deg, side by side (writes results/schemes.png).

    python examples/schemes.py [results]
"""

import sys
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from vlfs.scenario import Scenario
from vlfs.simulate import simulate

folder = Path(sys.argv[1] if len(sys.argv) > 1 else "results")
folder.mkdir(parents=True, exist_ok=True)
base = Scenario.from_toml(Path(__file__).with_name("paper.toml")).with_heading(0.0)
runs = {}
with warnings.catch_warnings():
    warnings.simplefilter("ignore", UserWarning)  # sea components above the database's range
    for label, solver in (
        ("Newmark (average acceleration)", {"scheme": "newmark"}),
        ("generalized-alpha, rho_inf = 0.5", {"scheme": "generalized-alpha", "rho_inf": 0.5}),
    ):
        scenario = base.with_keys(solver=solver)
        runs[label] = simulate(scenario).connector_force.sel(connector="C1") / 1e6

fig, axes = plt.subplots(2, 2, figsize=(12, 6), sharex=True, sharey="row", layout="constrained")
for col, (label, force) in enumerate(runs.items()):
    for row, direction in enumerate(("y", "z")):
        ax = axes[row, col]
        ax.plot(force.time, force.sel(direction=direction), lw=0.6)
        ax.set(xlim=(40, 80), title=f"{label}: C1 {direction}", ylabel="load (MN)")
        ax.grid(alpha=0.3)
for ax in axes[-1]:
    ax.set_xlabel("time (s)")
fig.savefig(folder / "schemes.png", dpi=110)
print(f"wrote {folder / 'schemes.png'}")
