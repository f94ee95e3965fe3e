"""Scenario files: validation errors name the file, the table and the key."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from vlfs.errors import InputError
from vlfs.scenario import Scenario
from vlfs.simulate import simulate

CHAIN = Path(__file__).parent / "scenarios" / "sphere_chain.toml"
TEXT = CHAIN.read_text()


def parse(text: str) -> Scenario:
    return Scenario.from_text(text, folder=CHAIN.parent, source="case.toml")


def test_the_chain_scenario_parses_with_its_variants():
    s = parse(TEXT)
    assert [m.name for m in s.modules] == ["A", "B", "C"]
    assert s.headings == [0.0]
    assert s.with_heading(75.0).headings == [75.0] and s.headings == [0.0]
    assert s.without_impacts().impacts == ()


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "amplitude = 1.0",
            "amplitude = 1.0\ncolour = 3",
            "case.toml:63: unknown key 'colour' in [sea]",
        ),
        ('between = ["A", "B"]', 'between = ["A", "D"]', "unknown module 'D'"),
        ('between = ["A", "B"]', 'between = ["A", "A"]', "cannot join module 'A' to itself"),
        ("dt = 0.05", "dt = 0.0", "case.toml:68: [time] dt must be > 0"),
        ("dt = 0.05", "dt = -0.1", "[time] dt must be > 0"),
        ("amplitude = 1.0", "amplitude = -1.0", "[sea] amplitude must be > 0"),
        (
            "mass = 261799.4",
            'mass = "heavy"',
            "case.toml:16: [[module]] #1 (A) mass must be a finite number",
        ),
        (
            "stiffness = [2e6, 3e6, 4e6]",
            "stiffness = [2e6, 3e6]",
            "stiffness must be a list of 3 numbers",
        ),
        ("[time]", "[timing]", "unknown top-level key 'timing'"),
        ('module = "A"', 'module = "Z"', "[[mooring]] #1 module: unknown module 'Z'"),
        (
            "inertia = [1.3e6, 1.3e6, 1.96e6]",
            "",
            "needs exactly one of 'radii_of_gyration' and 'inertia'",
        ),
        ('spectrum = "regular"', 'spectrum = "jonswap"', "[sea] jonswap needs 'hs'"),
        ("heading = 0.0", "heading = 0.0\nfixed = 1", "unknown key 'fixed' in [sea]"),
        ("memory = 40.0", "memory = 0.01", "[solver] memory (0.01 s) must be at least [time] dt"),
        (
            "memory = 40.0",
            "memory = 40.0\nrho_inf = 0.5",
            '[solver] rho_inf applies to scheme = "generalized-alpha"',
        ),
        (
            "memory = 40.0",
            'memory = 40.0\nscheme = "generalized-alpha"\nrho_inf = 1.5',
            "[solver] rho_inf must be in [0, 1]",
        ),
        ("memory = 40.0", "memory = 40.0\ngamma = 0.3", "[solver] gamma must be >= 0.5"),
        (
            "memory = 40.0",
            'memory = 40.0\nscheme = "rk4"\nbeta = 0.3',
            '[solver] beta and gamma apply to scheme = "newmark" (not to "rk4")',
        ),
        (
            "memory = 40.0",
            'memory = 40.0\nradiation = "fitted"',
            "[solver] radiation must be one of ('convolution', 'state-space')",
        ),
        (
            "memory = 40.0",
            "memory = 40.0\nstate_space_tolerance = 1e-3",
            '[solver] state_space_tolerance applies to radiation = "state-space"',
        ),
        (
            "memory = 40.0",
            'memory = 40.0\nradiation = "state-space"\nstate_space_tolerance = 0.0',
            "[solver] state_space_tolerance must be > 0",
        ),
        (
            "memory = 40.0",
            'memory = 40.0\nradiation = "state-space"\nstate_space_tolerance = 2.0',
            "[solver] state_space_tolerance must be < 1",
        ),
        (
            "memory = 40.0",
            "memory = 40.0\nstate_space_passive = false",
            '[solver] state_space_passive applies to radiation = "state-space"',
        ),
        (
            "memory = 40.0",
            'memory = 40.0\nradiation = "state-space"\nstate_space_passive = 1',
            "[solver] state_space_passive",
        ),
    ],
)
def test_bad_keys_are_named(old, new, message):
    text = TEXT.replace(old, new, 1)
    with pytest.raises(InputError, match=re.escape(message)):
        parse(text)


def test_impact_outside_the_simulated_time_is_refused():
    text = (
        TEXT
        + '\n[[impact]]\nmodule = "A"\nposition = [0.0, 5.0, 0.0]\n'
        + "force = [0.0, 1e6, 0.0]\nstart = 399.0\nduration = 3.0\n"
    )
    with pytest.raises(
        InputError,
        match=re.escape("[[impact]] #1 start + duration = 402.0 s is past the simulated 400.0 s"),
    ):
        parse(text)


def test_heading_outside_the_database_is_refused_naming_the_key():
    s = parse(TEXT.replace("heading = 0.0", "heading = 30.0"))
    with pytest.raises(
        InputError, match=re.escape("case.toml: [sea] heading: heading 30.0 deg is outside")
    ):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            s.structure()


def test_hydro_options_that_do_not_apply_are_refused():
    s = parse(TEXT.replace("[hydro]\n", "[hydro]\nrho = 1025.0\n"))
    with pytest.raises(InputError, match="option 'rho' does not apply to a Capytaine database"):
        s.load_hydro()


def test_toml_syntax_error_names_the_file():
    with pytest.raises(InputError, match=r"^case.toml: "):
        parse("[sea\n")


def test_messages_give_the_line_of_the_key_even_inside_a_multiline_array():
    text = TEXT.replace(
        "stiffness = [2e6, 3e6, 4e6]", "stiffness = [\n  2e6, # x\n  3e6,\n  4e6,\n]"
    )
    text = text.replace("dt = 0.05", "dt = 0.0")
    line = next(k for k, row in enumerate(text.splitlines(), 1) if row.startswith("dt ="))
    with pytest.raises(InputError, match=re.escape(f"case.toml:{line}: [time] dt must be > 0")):
        parse(text)


def test_changed_keys_are_checked_as_a_file_and_written_back():
    s = parse(TEXT)
    longer = s.with_keys(time={"duration": 800.0}, solver={"memory": None})
    assert (longer.time.duration, longer.time.dt, s.time.duration) == (800.0, 0.05, 400.0)
    assert longer.solver.memory == 60.0  # removed: the default
    again = Scenario.from_text(longer.text, folder=CHAIN.parent, source="again.toml")
    assert again.to_mapping() == longer.to_mapping()
    assert [m.position for m in again.modules] == [m.position for m in s.modules]
    with pytest.raises(InputError, match=re.escape("[time] dt must be > 0")):
        s.with_keys(time={"dt": -1.0})
    with pytest.raises(
        InputError, match=re.escape('rho_inf applies to scheme = "generalized-alpha"')
    ):
        s.with_keys(solver={"rho_inf": 0.5})
    with pytest.raises(InputError, match="no table 'clock'"):
        s.with_keys(clock={"dt": 1.0})


@pytest.mark.filterwarnings("ignore:.*lowest frequencies with NaN coefficients:UserWarning")
def test_output_every_keeps_every_kth_sample_of_the_same_run():
    every = parse(TEXT).with_keys(time={"duration": 80.0, "output_every": 4})
    full = simulate(every.with_keys(time={"output_every": None}))
    kept = simulate(every)
    assert kept.time.size == 401 and full.time.size == 1601
    assert np.array_equal(kept.connector_force.values, full.connector_force.values[::4])
    with pytest.raises(InputError, match=re.escape("[time] output_every must be an integer >= 1")):
        every.with_keys(time={"output_every": 0})


JONSWAP = (
    'spectrum = "jonswap"\nhs = 2.0\ntp = 8.0\nomega_min = 0.2\nomega_max = 3.0\ncomponents = 20'
)
IRREGULAR = TEXT.replace('spectrum = "regular"\namplitude = 1.0\nomega = 1.0', JONSWAP)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (TEXT.replace("ramp = 60.0", "ramp = 400.0"), "[time] ramp (400.0 s) must be shorter"),
        (
            TEXT.replace('spectrum = "regular"', JONSWAP),
            "[sea] amplitude applies to spectrum = 'regular' (not to 'jonswap')",
        ),
        (
            IRREGULAR.replace('"jonswap"', '"pm"') + "",
            None,
        ),
        (
            IRREGULAR.replace('"jonswap"', '"pm"').replace("tp = 8.0", "tp = 8.0\ngamma = 2.0"),
            "[sea] gamma applies to spectrum = 'jonswap' (not to 'pm')",
        ),
        (
            IRREGULAR.replace("tp = 8.0", "tp = 0.01"),
            "holds 0.0% of the variance of the jonswap spectrum of tp = 0.01 s",
        ),
        (
            TEXT
            + '\n[[impact]]\nmodule = "A"\nposition = [0.0, 5.0, 0.0]\nforce = [0.0, 1e6, 0.0]\n'
            "start = 100.0\nduration = 3.0\nseries = [[0.0, 1.0], [3.0, 0.0]]\n",
            '[[impact]] #1 series applies to shape = "series" (not to "rectangular")',
        ),
        (TEXT.replace("heading = 0.0", "heading = [0.0, 360.0]"), "must not repeat a heading"),
    ],
    ids=["ramp", "amplitude", "pm", "gamma", "range", "series", "heading"],
)
def test_set_ups_that_mean_nothing_are_refused(text, message):
    if message is None:
        assert parse(text).sea.spectrum == "pm"  # the base of the next case is sound
        return
    with pytest.raises(InputError, match=re.escape(message)):
        parse(text)


def test_a_heading_is_taken_modulo_360_and_named_so():
    assert parse(TEXT.replace("heading = 0.0", "heading = [400.0, -90.0]")).headings == [
        40.0,
        270.0,
    ]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            TEXT.replace("dt = 0.05", "dt = 0.5"),
            "[time] dt = 0.5 s gives 12.6 steps per period of the sea (6.28319 s)",
        ),
        (
            IRREGULAR.replace("tp = 8.0", "tp = 3.0"),
            "holds 83.1% of the variance of the jonswap spectrum of tp = 3 s",
        ),
        (
            TEXT.replace("dt = 0.05", "dt = 0.25")
            + '\n[[impact]]\nmodule = "A"\nposition = [0.0, 5.0, 0.0]\nforce = [0.0, 1e6, 0.0]\n'
            "start = 100.1\nduration = 1.0\n",
            "[[impact]] #1 duration = 1 s is 4.0 steps of [time] dt = 0.25 s; sampled so, its "
            "impulse is 1e+06 N s against 1e+06 N s",
        ),
        (
            TEXT.replace("position = [5.196152, 3.000000, 1.0]", "position = [1005.2, 3.0, 1.0]"),
            "[[connector]] #1 (AB) position [1005.2, 3.0, 1.0] is ",  # from A and from B
        ),
    ],
    ids=["dt-sea", "range", "dt-impact", "far"],
)
def test_set_ups_that_are_poor_are_warned_about_naming_the_key(text, message):
    with pytest.warns(UserWarning, match=re.escape(message)):
        parse(text)
