"""Fenders (``[[fender]]``): a compression-only contact with regularised Coulomb
friction, on the paper's chain pushed onto a quay by its collision."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import vlfs
from vlfs.errors import InputError
from vlfs.scenario import Scenario
from vlfs.simulate import simulate

PAPER = Path(__file__).parents[1] / "examples" / "paper.toml"
# The paper's sea reaches 5 rad/s, its database 2.5 rad/s: reported on reading.
pytestmark = pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning")
# A quay fender on M1's -y side, 0.5 m off: the collision pushes the chain onto it.
FENDER = """
[[fender]]
name = "quay"
module = "M1"
position = [101.25, -57.5, 0.0]
normal = [0.0, 1.0, 0.0]
stiffness = 5e7
clearance = 0.5
"""
MOORING = """
[[mooring]]
name = "quay"
module = "M1"
position = [101.25, -57.5, 0.0]
stiffness = [0.0, 5e7, 0.0]
law.y = { type = "compression-only", clearance = 0.5 }
"""


def paper_with(extra: str) -> Scenario:
    text = PAPER.read_text() + extra
    return Scenario.from_text(text, folder=PAPER.parent, source="paper_fender.toml")


def test_a_fender_without_friction_is_a_compression_only_mooring():
    fender = simulate(paper_with(FENDER).with_heading(0.0))
    mooring = simulate(paper_with(MOORING).with_heading(0.0))
    normal = fender.fender_force.sel(fender="quay", component="normal").values
    assert normal.max() > 1e6 and np.all(normal >= 0.0)
    assert np.all(fender.fender_force.sel(component=["tangent 1", "tangent 2"]).values == 0.0)
    assert "component" not in mooring.coords, "the fenders' components only with fenders"
    for name in ("connector_force", "motion"):
        a, b = fender[name].values, mooring[name].values
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b)), name


def test_fender_friction_is_at_most_its_coefficient_times_the_normal_force():
    # Its two tangents slide together: the friction's magnitude is mu N at most.
    with_friction = FENDER + "friction = 0.3\nslip = 0.01\n"
    data = simulate(paper_with(with_friction).with_heading(75.0))
    force = data.fender_force.sel(fender="quay").values
    normal, tangent = force[:, 0], np.hypot(force[:, 1], force[:, 2])
    touching = normal > 0.0
    assert np.any(touching) and np.all(tangent[~touching] == 0.0)
    assert np.all(tangent <= 0.3 * normal * (1 + 1e-9))
    assert tangent[touching].max() > 0.05 * normal.max()
    without = simulate(paper_with(FENDER).with_heading(75.0))
    assert not np.allclose(data.motion.values, without.motion.values)


@pytest.mark.parametrize(
    "replace, message",
    [
        (("normal = [0.0, 1.0, 0.0]", "normal = [0.0, 0.0, 0.0]"), r"normal must not be zero"),
        (('module = "M1"\n', 'module = "M1"\nagainst = "M9"\n'), r"against: unknown module 'M9'"),
        (('module = "M1"\n', 'module = "M1"\nagainst = "M1"\n'), r"against must be another module"),
    ],
)
def test_a_bad_fender_is_named_by_its_file_line_and_key(replace, message):
    where = r"paper_fender.toml:\d+: \[\[fender\]\] #1 \(quay\) "
    with pytest.raises(InputError, match=where + message):
        paper_with(FENDER.replace(*replace))


def test_a_fender_point_far_from_its_module_is_warned_about():
    far = FENDER.replace("position = [101.25, -57.5, 0.0]", "position = [5000.0, -57.5, 0.0]")
    where = r"paper_fender.toml:\d+: \[\[fender\]\] #1 \(quay\) position"
    with pytest.warns(UserWarning, match=where + r".* from module 'M1'.*on the module\?"):
        paper_with(far)


def test_the_frequency_domain_refuses_a_fender():
    with pytest.raises(InputError, match=r"\[\[fender\]\] #1 \(quay\): the frequency-domain"):
        vlfs.rao(paper_with(FENDER).with_heading(0.0), np.linspace(0.2, 1.0, 5))


def test_a_campaign_with_a_fender_runs_each_case_as_simulate_does():
    from vlfs.montecarlo import montecarlo, seed_sequence

    scenario = paper_with(FENDER + "friction = 0.3\n").with_heading(0.0)
    campaign = montecarlo(scenario, 2, duration=100.0, histories=[1], progress=False)
    alone = simulate(scenario, waves=scenario.waves(seed_sequence(scenario.sea.seed, 1)))
    history = campaign.connector_force.sel(case="waves+impact", history_seed=1).values
    scale = np.abs(history).max()
    assert np.max(np.abs(history - alone.connector_force.values)) < 1e-9 * scale
