"""Rewrites the state-space entries of golden.npz that hold a single run.

A single run with the state-space fit is a lock-step group of width 1, the
arithmetic of a campaign's seed. Commit fdbb6a5 (make_golden.py) stepped a
single run's modes in another order: its loads differ from these by round-off
grown over the 100 s run, at most 1.1e-9 of each output's scale (sway), 1.5e-13
(surge). ``statespace_connector_force`` is such a run, and so is the impact's
response that a campaign adds to its seeds' outputs (case 1 of
``statespace_campaign_*``); the seeds themselves (case 0) must be unchanged.
Run from the repository's top folder with vlfs installed
(``python -W ignore tests/data/regression/update_state_space_run.py``).
"""

import numpy as np
from vlfs.montecarlo import montecarlo
from vlfs.scenario import Scenario
from vlfs.simulate import simulate

EVERY = 5
PATH = "tests/data/regression/golden.npz"

with np.load(PATH) as stored:
    out = dict(stored)
text = open("examples/paper.toml").read()
ss = Scenario.from_text(
    text.replace("[solver]", '[solver]\nradiation = "state-space"', 1),
    folder="examples",
    source="paper-ss",
)


def replace(name, new, unchanged=None):
    """Stores ``new`` as ``name``, printing its change; ``unchanged`` must be equal."""
    old = out[name]
    if unchanged is not None:
        assert np.array_equal(new[unchanged], old[unchanged]), f"{name}: {unchanged} changed"
    scale = np.max(np.abs(old), axis=tuple(range(old.ndim - 2)))
    change = np.max(np.abs(new - old), axis=tuple(range(old.ndim - 2)))
    print(f"{name}: largest change / scale {np.max(change / np.where(scale > 0, scale, 1)):.3g}")
    out[name] = new


replace(
    "statespace_connector_force",
    simulate(ss.with_heading(0.0)).connector_force.values[::EVERY],
)
campaign = montecarlo(ss.with_heading(0.0), 2, duration=100.0, progress=False)
for name in ("max", "min", "mean", "std"):
    replace(f"statespace_campaign_{name}", campaign[name].values, unchanged=0)
np.savez_compressed(PATH, **out)
