"""How far the state-space fit's connector loads are from the convolution, by memory.

Over ``--duration`` s of the paper's seas (examples/paper.toml, waves only, seeds 0
and 1, at 0 and 75 deg), the largest RMS difference of any connector's load in
any direction, relative to that load's RMS (loads below 1e-3 of the largest RMS
left out): the state-space fit at its default tolerance against the convolution
of the same kernel length, and each convolution against the next longer one (how
converged the memory is).

    python benches/state_space_accuracy.py [--memory 60 120 180] [--duration 600]
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np
from vlfs.montecarlo import montecarlo
from vlfs.scenario import Scenario

PAPER = Path(__file__).parents[1] / "examples" / "paper.toml"
SEEDS = [0, 1]


def loads(heading: float, memory: float, radiation: str, duration: float) -> np.ndarray:
    """Connector loads (seed, time, connector, direction) of the paper's seas."""
    scenario = Scenario.from_toml(PAPER).with_heading(heading).without_impacts()
    scenario = scenario.with_keys(solver={"memory": memory, "radiation": radiation})
    data = montecarlo(scenario, SEEDS, duration=duration, histories=SEEDS, progress=False)
    return data.connector_force.values


def largest_rms_difference(reference: np.ndarray, other: np.ndarray) -> float:
    """Largest RMS of ``other - reference`` over the RMS of ``reference`` (per seed,
    connector and direction; loads below 1e-3 of a seed's largest RMS left out)."""
    rms = np.sqrt(np.mean(reference**2, axis=1))
    difference = np.sqrt(np.mean((other - reference) ** 2, axis=1))
    kept = rms > 1e-3 * rms.max(axis=(1, 2), keepdims=True)
    return float(np.max(difference[kept] / rms[kept]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--memory", type=float, nargs="+", default=[60.0, 120.0, 180.0])
    parser.add_argument("--duration", type=float, default=600.0)
    args = parser.parse_args()
    warnings.simplefilter("ignore", UserWarning)  # sea components above the database's range
    memories = sorted(args.memory)
    print(f"largest relative RMS difference of the connector loads over {args.duration:g} s")
    for heading in (0.0, 75.0):
        exact = {m: loads(heading, m, "convolution", args.duration) for m in memories}
        for m in memories:
            fitted = loads(heading, m, "state-space", args.duration)
            print(
                f"  {heading:4g} deg, {m:5g} s: state-space vs convolution "
                f"{largest_rms_difference(exact[m], fitted):7.2%}"
            )
        for shorter, longer in zip(memories, memories[1:], strict=False):
            print(
                f"  {heading:4g} deg: convolution {shorter:g} s vs {longer:g} s "
                f"{largest_rms_difference(exact[longer], exact[shorter]):7.2%}"
            )


if __name__ == "__main__":
    main()
