"""Writes golden.npz, the regression baseline of tests/test_regression.py.

Run from the repository's top folder with the vlfs of commit fdbb6a5 installed
(``python -W ignore tests/data/regression/make_golden.py``):
the results of the code before the typed scenario model, which the tests hold
the current code to (1e-12 of each output's scale). Every fifth sample is kept.
``statespace_connector_force`` was then rewritten by update_state_space_run.py
(a single run became the campaign's group of width 1; see there).
"""

import numpy as np
from vlfs.montecarlo import montecarlo
from vlfs.scenario import Scenario
from vlfs.simulate import simulate
from vlfs.study import run_study

EVERY = 5
out = {}


def text_with(path, replace):  # the scenario text with replacements
    text = open(path).read()
    for a, b in replace:
        assert a in text, a
        text = text.replace(a, b)
    return text


paper = Scenario.from_toml("examples/paper.toml")
study = run_study(paper)
out["paper_connector_force"] = study.connector_force.transpose(
    "heading", "case", "time", "connector", "direction"
).values[:, :, ::EVERY]
out["paper_motion"] = study.motion.transpose("heading", "case", "time", "module", "dof").values[
    :, :, ::EVERY
]
print("paper", out["paper_connector_force"].shape)

# generalized-alpha at 75 deg with the impact
text = text_with("examples/paper.toml", [])
alpha = Scenario.from_text(
    text.replace('scheme = "newmark"', 'scheme = "generalized-alpha"\nrho_inf = 0.5', 1),
    folder="examples",
    source="paper-alpha",
)
out["alpha_connector_force"] = simulate(alpha.with_heading(75.0)).connector_force.values[::EVERY]

# state-space radiation at 0 deg
ss = Scenario.from_text(
    text.replace("[solver]", '[solver]\nradiation = "state-space"', 1),
    folder="examples",
    source="paper-ss",
)
out["statespace_connector_force"] = simulate(ss.with_heading(0.0)).connector_force.values[::EVERY]

# campaign: exact convolution, 75 deg, peaks and a history
camp = montecarlo(
    paper.with_heading(75.0), 4, duration=200.0, histories=[1], peaks=3, progress=False
)
for name in ("max", "min", "mean", "std", "peaks", "cycles"):
    out[f"campaign_{name}"] = camp[name].values
out["campaign_history"] = camp.connector_force.values[:, :, ::EVERY]
# campaign with the state-space fit
camp = montecarlo(ss.with_heading(0.0), 2, duration=100.0, progress=False)
for name in ("max", "min", "mean", "std"):
    out[f"statespace_campaign_{name}"] = camp[name].values

for name, path in (
    ("sphere", "tests/scenarios/sphere_chain.toml"),
    ("rm3", "tests/scenarios/rm3_regular_cic.toml"),
):
    s = Scenario.from_toml(path)
    data = run_study(s)
    out[f"{name}_connector_force"] = data.connector_force.transpose(
        "heading", "case", "time", "connector", "direction"
    ).values[:, :, ::EVERY]
    out[f"{name}_motion"] = data.motion.transpose(
        "heading", "case", "time", "module", "dof"
    ).values[:, :, ::EVERY]
for k, v in out.items():
    print(k, v.shape, v.dtype)
np.savez_compressed("tests/data/regression/golden.npz", **out)
