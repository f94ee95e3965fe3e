"""Time-domain simulation of a scenario: the Cummins equation of the RMFC model."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import xarray as xr

from .engine import CumminsResult
from .hydro import DOF_NAMES
from .memory_budget import require_memory
from .ordered import weighted_sum
from .provenance import provenance
from .scenario import Scenario
from .scenario_model import ScenarioModel, ramp_factor, ship_contact
from .sea import WaveComponents
from .structure import Structure

DIRECTIONS = ("x", "y", "z")


def labels(structure: Structure) -> dict[str, list[str]]:
    """Coordinates naming modules, DOFs, connectors and force directions."""
    return {
        "module": [m.name for m in structure.modules],
        "dof": list(DOF_NAMES),
        "connector": [c.name for c in structure.connectors],
        "direction": list(DIRECTIONS),
    }


def connector_stopped(structure: Structure, stopped: np.ndarray | None) -> np.ndarray:
    """Per connector, the time (s) from which it carried nothing, ``(..., n_connectors)``,
    from its springs' ``stopped`` times ``(..., n_springs)`` (the engine's
    ``broken_at``, springs in the order of :meth:`~vlfs.structure.Structure.springs`,
    NaN for none); NaN for a connector that never stopped (or ``stopped`` is None)."""
    if stopped is None:
        return np.full(len(structure.connectors), np.nan)
    out = np.full((*stopped.shape[:-1], len(structure.connectors)), np.nan)
    for e, spring in enumerate(structure.springs()):
        if spring.link < out.shape[-1]:
            out[..., spring.link] = np.fmin(out[..., spring.link], stopped[..., e])
    return out


def fender_results(model: ScenarioModel, result: CumminsResult) -> dict[str, Any]:
    """The ``[[fender]]`` results of a run of ``model``: ``fender_force`` (time, fender,
    component), the force each fender exerts on its module along its normal (>= 0)
    and its two tangents (:meth:`~vlfs.scenario.FenderTable.directions`), N."""
    springs = model.fender_springs()
    if not springs:
        return {}
    assert result.spring_force is not None
    force = np.zeros((result.spring_force.shape[0], len(springs), 3))
    for k, own in enumerate(springs):
        force[:, k, : len(own)] = -result.spring_force[:, own]
    return {
        "fender_force": (
            ("time", "fender", "component"),
            force,
            {
                "units": "N",
                "description": "the force the fender exerts on its module: along its normal "
                "(>= 0), its horizontal tangent normal x z and the third direction",
            },
        )
    }


#: The per-ship statistics of a collision by contact, their units and meanings, as
#: :func:`ship_results` gives them (dims ``ship``) and campaigns (dims ``seed, ship``).
SHIP_STATISTICS: dict[str, dict[str, str]] = {
    "ship_peak_force": {"units": "N", "description": "the largest contact force of its bow"},
    "ship_max_indentation": {
        "units": "m",
        "description": "the deepest its bow went past the struck point (negative: it never "
        "reached it)",
    },
    "ship_crushing_energy": {
        "units": "J",
        "description": "the energy its bow's crushing absorbed: the contact force's work on "
        "the indentation (trapezoid rule over the steps)",
    },
    "ship_work_on_structure": {
        "units": "J",
        "description": "the contact force's work on the struck point's displacement along "
        "the course (trapezoid rule over the steps)",
    },
    "ship_impulse": {
        "units": "N s",
        "description": "the contact force's impulse on the struck point along the course "
        "(trapezoid rule): the momentum the ship lost",
    },
    "ship_contact_start": {
        "units": "s",
        "description": "the first sample its bow carried force; NaN if it never touched",
    },
    "ship_contact_end": {
        "units": "s",
        "description": "the last sample its bow carried force (it separated after it); NaN "
        "if it never touched or was still in contact at the record's end",
    },
    "ship_contact_duration": {
        "units": "s",
        "description": "ship_contact_end - ship_contact_start",
    },
    "ship_final_velocity": {
        "units": "m/s",
        "description": "its velocity along its course at the record's end (negative: it rebounded)",
    },
}


def contact_times(
    first: np.ndarray, last: np.ndarray, n_steps: int, dt: float
) -> dict[str, np.ndarray]:
    """``ship_contact_start``, ``ship_contact_end`` and ``ship_contact_duration`` (s) of
    the first and last steps a contact carried force (-1: never) in a record of
    ``n_steps`` samples (:data:`SHIP_STATISTICS`)."""
    start = np.where(first >= 0, first * dt, np.nan)
    end = np.where((last >= 0) & (last < n_steps - 1), last * dt, np.nan)
    return {
        "ship_contact_start": start,
        "ship_contact_end": end,
        "ship_contact_duration": end - start,
    }


def ship_results(model: ScenarioModel, result: CumminsResult) -> dict[str, Any]:
    """The ``[[ship]]`` results of a run of ``model`` (the ships' DOFs after the
    structure's free ones): ``ship_force`` and ``ship_indentation`` (time, ship),
    ``ship_velocity`` (time, ship), and the statistics of :data:`SHIP_STATISTICS`
    (ship): peak force, deepest indentation, crushing energy, the work on the
    struck point, the impulse, the contact's start, end and duration and the final
    velocity. With Newmark's average acceleration the ship's kinetic energy lost is
    ``ship_crushing_energy + ship_work_on_structure`` and its momentum lost
    ``ship_impulse``, to round-off."""
    ships, contacts = model.scenario.ships, model.ship_springs()
    if not ships:
        return {}
    assert result.spring_force is not None and result.spring_displacement is not None
    assert result.velocity is not None and result.displacement is not None
    n_free = model.free.size
    force = -result.spring_force[:, contacts]
    gaps = np.array([s.gap() for s in ships])
    indentation = -result.spring_displacement[:, contacts] - gaps
    maps = np.array(
        [ship_contact(model.structure, model.scenario, k).map[:n_free] for k in range(len(ships))]
    )
    point = weighted_sum(result.displacement[:, :n_free], maps.T)  # struck points along the courses

    def trapezoid(values: np.ndarray) -> np.ndarray:
        return np.sum(0.5 * (force[1:] + force[:-1]) * np.diff(values, axis=0), axis=0)

    steps = np.arange(force.shape[0])
    touching = force != 0.0
    first = np.where(touching.any(axis=0), np.argmax(touching, axis=0), -1)
    last = np.where(touching.any(axis=0), steps.size - 1 - np.argmax(touching[::-1], axis=0), -1)
    velocity = result.velocity[:, n_free : n_free + len(ships)]
    statistics = {
        "ship_peak_force": force.max(axis=0),
        "ship_max_indentation": indentation.max(axis=0),
        "ship_crushing_energy": trapezoid(indentation),
        "ship_work_on_structure": trapezoid(point),
        "ship_impulse": trapezoid(steps[:, None] * model.scenario.time.dt),
        **contact_times(first, last, steps.size, model.scenario.time.dt),
        "ship_final_velocity": velocity[-1],
    }
    return {
        "ship_force": (
            ("time", "ship"),
            force,
            {"units": "N", "description": "the contact force of its bow, >= 0"},
        ),
        "ship_indentation": (
            ("time", "ship"),
            indentation,
            {
                "units": "m",
                "description": "how far its bow is past the struck point along its course "
                "(negative before contact and after separation)",
            },
        ),
        "ship_velocity": (
            ("time", "ship"),
            velocity,
            {"units": "m/s", "description": "its velocity along its course"},
        ),
        **{name: (("ship",), values, SHIP_STATISTICS[name]) for name, values in statistics.items()},
    }


def simulate(
    scenario: Scenario,
    *,
    waves: WaveComponents | None = None,
    progress: Callable[[int], object] | None = None,
) -> xr.Dataset:
    """Runs a single-heading scenario in the time domain.

    Parameters
    ----------
    scenario : Scenario
        A scenario with a single ``[sea] heading`` (:meth:`Scenario.with_heading`).
    waves : WaveComponents, optional
        Replaces the scenario's sea (e.g. a campaign seed's realisation).
    progress : callable, optional
        Called with the number of time steps just taken, as the engine steps (about
        every 0.1 s of work), e.g. a ``tqdm`` bar's ``update``.

    Returns
    -------
    xarray.Dataset
        ``connector_force`` (time, connector, direction) in N (the force the first
        module of each connector exerts on the second), ``connector_displacement``
        (time, connector, direction) in m (the second module's point minus the
        first's), ``connector_broken_at`` (connector) in s (NaN while it carries
        load), ``motion`` (time, module,
        dof) in m and rad about each module's reference point, ``wave_elevation``
        (time) in m at the global origin and ``impact_force`` (time, impact,
        direction) in N; with ``[[fender]]`` tables, ``fender_force`` (time, fender,
        component) in N (:func:`fender_results`); with ``[[ship]]`` tables, ``ship_force``,
        ``ship_indentation`` and ``ship_velocity`` (time, ship) in N, m and m/s, and
        per ship its peak force, deepest indentation, crushing energy, work on the
        structure, impulse, contact times and final velocity (``ship_peak_force`` ...,
        :data:`SHIP_STATISTICS`, :func:`ship_results`); the attributes
        hold the scenario text, the package
        version, the seed, the scheme and the radiation model (``radiation``; for
        ``"state-space"`` the fit's ``state_space_states``, ``state_space_error``,
        the relative frequency-response error, and ``state_space_kernel_error``,
        see :class:`vlfs.hydro.statespace.StateSpace`).
    """
    heading = scenario.single_heading()
    model = ScenarioModel.of(scenario)
    structure = model.structure
    dt, samples = scenario.time.dt, round(scenario.time.duration / scenario.time.dt) + 1
    per_sample = 5 * structure.free.size + 2 * model.engine.n_outputs + structure.n_dof
    require_memory(
        8.0 * samples * (per_sample + 3 * len(scenario.impacts)),
        f"{scenario.source}: [time] duration = {scenario.time.duration:g} s at dt = {dt:g} s "
        f"({samples} samples of every state)",
        "run vlfs montecarlo instead (statistics reduced as it steps, in flat memory), "
        "or shorten the record",
    )
    t = scenario.time.samples()

    waves = scenario.waves() if waves is None else waves
    impacts = scenario.impact_loads()
    impact_history = np.zeros((t.size, len(impacts), 3))
    for k, impact in enumerate(impacts):
        impact_history[:, k] = np.outer(impact.factor(t), impact.force)

    def external_force(t: np.ndarray) -> np.ndarray:
        return model.wave_force(t, waves) + model.impact_force(t)

    midpoint = external_force(t[:-1] + dt / 2) if scenario.solver.scheme == "rk4" else None
    result = model.engine.simulate(
        external_force(t),
        force_midpoint=midpoint,
        progress=progress,
        v0=model.initial_velocity(),
    )
    n_free = structure.free.size
    assert result.displacement is not None, "simulate stores the states"
    motion = np.zeros((t.size, structure.n_dof))
    motion[:, structure.free] = result.displacement[:, :n_free]
    n_conn = len(structure.connectors)
    loads = (result.output if result.output is not None else np.zeros((t.size, 0))).reshape(
        t.size, n_conn, 3
    )
    stretch = weighted_sum(motion, structure.connector_stretch().T)
    hydro = structure.hydro
    data = xr.Dataset(
        {
            "connector_force": (
                ("time", "connector", "direction"),
                loads,
                {"units": "N", "description": "force the first module exerts on the second"},
            ),
            "connector_displacement": (
                ("time", "connector", "direction"),
                stretch.reshape(t.size, n_conn, 3),
                {"units": "m", "description": "the second module's point minus the first's"},
            ),
            "connector_broken_at": (
                ("connector",),
                connector_stopped(structure, result.broken_at),
                {
                    "units": "s",
                    "description": "time from which the connector carried nothing (it broke "
                    "or was released); NaN while it carries load",
                },
            ),
            "motion": (
                ("time", "module", "dof"),
                motion.reshape(t.size, -1, 6),
                {"units": "m (surge, sway, heave), rad (roll, pitch, yaw)"},
            ),
            "wave_elevation": (
                ("time",),
                waves.elevation(0.0, 0.0, t, hydro.g, hydro.water_depth)
                * ramp_factor(t, scenario.time.ramp),
                {"units": "m"},
            ),
            "impact_force": (("time", "impact", "direction"), impact_history, {"units": "N"}),
            **fender_results(model, result),
            **ship_results(model, result),
        },
        coords={
            "time": ("time", t, {"units": "s"}),
            **labels(structure),
            "impact": scenario.impact_names(),
            "ship": scenario.ship_names(),
            "fender": scenario.fender_names(),
            **({"component": ["normal", "tangent 1", "tangent 2"]} if scenario.fenders else {}),
        },
        attrs={
            "title": scenario.title,
            "heading_deg": heading,
            "seed": scenario.sea.seed,
            "dt_s": dt,
            "ramp_s": scenario.time.ramp,
            **model.attributes(),
            **provenance(),
            "hydro_source": str(hydro.dataset.attrs.get("source", "")),
            "scenario": scenario.text,
        },
    )
    return data.isel(time=slice(None, None, scenario.time.output_every))
