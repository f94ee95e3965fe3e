"""The on-disk cache of state-space fits (vlfs.cache)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from vlfs.hydro.statespace import StateSpace
from vlfs.radiation import fitted, radiation_fit
from vlfs.scenario import Scenario
from vlfs.scenario_model import model_arrays

HERE = Path(__file__).parent
RADIATION = sys.modules["vlfs.radiation"]


def state_space(name: str) -> tuple[Scenario, np.ndarray]:
    scenario = Scenario.from_toml(HERE / "scenarios" / name)
    scenario = scenario.with_keys(solver={"radiation": "state-space"})
    return scenario, model_arrays(scenario.structure(), scenario)["kernel"]


@pytest.fixture
def cache_folder(tmp_path, monkeypatch) -> Path:
    """An empty cache folder, and no fit kept in memory."""
    monkeypatch.setenv("VLFS_CACHE_DIR", str(tmp_path / "cache"))
    fitted.cache_clear()
    return tmp_path / "cache"


def refuse(*args, **kwargs):
    raise AssertionError("fitted again instead of reading the cache")


def same(a: StateSpace, b: StateSpace) -> bool:
    return all(getattr(a, k).tobytes() == getattr(b, k).tobytes() for k in "abc") and (
        (a.error, a.orders, a.blocks, a.kernel_error, a.correction)
        == (b.error, b.orders, b.blocks, b.kernel_error, b.correction)
    )


def test_a_fit_is_read_back_from_the_cache_bit_for_bit(cache_folder, monkeypatch):
    scenario, kernel = state_space("rm3_regular_cic.toml")
    first = radiation_fit(scenario, kernel)
    (entry,) = cache_folder.glob("statespace-*.npz")
    fitted.cache_clear()
    fit_kernel = RADIATION.fit_kernel
    monkeypatch.setattr(RADIATION, "fit_kernel", refuse)
    assert same(radiation_fit(scenario, kernel), first)
    # another tolerance is another entry
    monkeypatch.setattr(RADIATION, "fit_kernel", fit_kernel)
    scenario = scenario.with_keys(solver={"state_space_tolerance": 1e-2})
    with pytest.warns(UserWarning, match="passivity correction"):  # coarse: 2.9%
        radiation_fit(scenario, kernel)
    assert len(list(cache_folder.glob("statespace-*.npz"))) == 2 and entry.exists()


def test_an_unreadable_entry_is_reported_and_made_again(cache_folder):
    scenario, kernel = state_space("rm3_regular_cic.toml")
    first = radiation_fit(scenario, kernel)
    (entry,) = cache_folder.glob("statespace-*.npz")
    entry.write_bytes(b"not a fit")
    fitted.cache_clear()
    with pytest.warns(UserWarning, match="cannot be read"):
        again = radiation_fit(scenario, kernel)
    assert same(again, first) and same(StateSpace.load(entry), first)


def test_the_cache_can_be_turned_off_and_an_unwritable_folder_does_not_stop_a_run(
    cache_folder, monkeypatch, tmp_path
):
    scenario, kernel = state_space("rm3_regular_cic.toml")
    monkeypatch.setenv("VLFS_CACHE_DIR", "off")
    assert radiation_fit(scenario, kernel) is not None
    assert not cache_folder.exists()
    blocked = tmp_path / "a file"
    blocked.write_text("")
    monkeypatch.setenv("VLFS_CACHE_DIR", str(blocked))
    fitted.cache_clear()
    with pytest.warns(UserWarning, match="cannot write the cache entry"):
        assert radiation_fit(scenario, kernel) is not None
