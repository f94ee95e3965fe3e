"""A scenario's structure and its engine model on the free DOFs: what
:func:`vlfs.simulate`, :func:`vlfs.montecarlo` and the benchmarks run."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import engine
from .hydro.statespace import StateSpace
from .nonlinear import NonlinearSpring, compression_only
from .ordered import weighted_sum
from .radiation import radiation_attributes, radiation_fit
from .scenario import FenderTable, Scenario
from .sea import WaveComponents
from .structure import Structure

#: Bytes of complex phases a chunk of the wave-force sum may hold at once.
WAVE_CHUNK = 64 * 2**20


def ramp_factor(t: np.ndarray, ramp: float) -> np.ndarray:
    """Cosine start-up ramp ``(1 - cos(pi t / ramp)) / 2`` for ``t < ramp``, then 1."""
    if ramp <= 0:
        return np.ones_like(t)
    return np.where(t < ramp, 0.5 * (1 - np.cos(np.pi * np.minimum(t, ramp) / ramp)), 1.0)


def ship_contact(structure: Structure, scenario: Scenario, k: int) -> NonlinearSpring:
    """The contact of ``[[ship]]`` #k (the engine's DOF ``n_free + k`` its displacement
    along its course, m) with its module, on the engine's DOFs: ``delta`` is the
    struck point's displacement along the course minus the ship's, so the bow, which
    starts ``gap`` short of the point, indents it by ``-delta - gap``; the law is the
    bow's crushing force against that indentation, compression only, plastic with
    the bow's unloading stiffness."""
    ship = scenario.ships[k]
    module = [m.name for m in scenario.modules].index(ship.module)
    free = structure.free
    point = structure.point_load(module, np.asarray(ship.position), ship.direction())[free]
    row = np.zeros(free.size + len(scenario.ships))
    row[: free.size] = point
    row[free.size + k] = -1.0
    crushing = np.asarray(ship.crushing)
    gap = ship.gap()
    displacement = np.concatenate([-gap - crushing[::-1, 0], [-gap + 1.0]])
    force = np.concatenate([-crushing[::-1, 1], [0.0]])
    return NonlinearSpring(
        row, displacement.tolist(), force.tolist(), unloading_stiffness=ship.unloading_stiffness
    )


def fender_springs(structure: Structure, scenario: Scenario, first: int) -> list[NonlinearSpring]:
    """Each ``[[fender]]``'s springs on the structure's free DOFs, numbered from
    ``first`` among the model's: along its normal, a compression-only law (``delta``
    the normal displacement of ``module``'s point less ``against``'s, the fender
    touching at ``-clearance``), then with friction one regularised Coulomb element
    along each tangent, pressed by it, the two each other's partner."""
    springs: list[NonlinearSpring] = []
    for fender in scenario.fenders:
        normal, *tangents = fender.directions()
        law = compression_only(fender.stiffness, fender.clearance)
        springs.append(
            NonlinearSpring.with_law(fender_map(structure, scenario, fender, normal), law)
        )
        if fender.friction > 0.0:
            pressing = first + len(springs) - 1
            springs += [
                NonlinearSpring.coulomb(
                    fender_map(structure, scenario, fender, t),
                    pressing,
                    fender.friction,
                    fender.slip,
                    partner=pressing + 2 - k,
                )
                for k, t in enumerate(tangents)
            ]
    return springs


def fender_map(
    structure: Structure, scenario: Scenario, fender: FenderTable, direction: np.ndarray
) -> np.ndarray:
    """The map (on the free DOFs) of the displacement along ``direction`` of
    ``fender``'s point on its module, less that on the module it pushes against."""
    modules = [m.name for m in scenario.modules]
    position = np.asarray(fender.position)
    row = structure.point_load(modules.index(fender.module), position, direction)
    if fender.against is not None:
        row = row - structure.point_load(modules.index(fender.against), position, direction)
    return row[structure.free]


def with_springs(arrays: dict[str, Any], added: list[NonlinearSpring]) -> None:
    """Appends ``added`` to ``arrays``' springs (of :func:`model_arrays`), which no
    output reads: zero columns of ``output_springs`` where there are outputs."""
    if not added:
        return
    q, d = arrays["output_springs"], arrays["output_displacement"]
    if q is not None or d is not None:
        q = np.zeros((d.shape[0], len(arrays["nonlinear"]))) if q is None else q
        arrays["output_springs"] = np.ascontiguousarray(
            np.hstack([q, np.zeros((q.shape[0], len(added)))])
        )
    arrays["nonlinear"] = arrays["nonlinear"] + added


def with_fenders(arrays: dict[str, Any], structure: Structure, scenario: Scenario) -> None:
    """Adds to ``arrays`` (of :func:`model_arrays`) the ``[[fender]]`` springs
    (:func:`fender_springs`) after the links', outputs unchanged."""
    with_springs(arrays, fender_springs(structure, scenario, len(arrays["nonlinear"])))


def with_ships(arrays: dict[str, Any], structure: Structure, scenario: Scenario) -> None:
    """Adds to ``arrays`` (of :func:`model_arrays`) a DOF for each ``[[ship]]`` (its
    mass with its added mass, free of every other force but its contact's) and its
    contact spring (:func:`ship_contact`), outputs unchanged."""
    ships = len(scenario.ships)
    if not ships:
        return
    n = arrays["mass"].shape[0]

    def padded(matrix: np.ndarray, fill: Sequence[float] = ()) -> np.ndarray:
        out = np.zeros((*matrix.shape[:-2], n + ships, n + ships))
        out[..., :n, :n] = matrix
        out[..., range(n, n + ships), range(n, n + ships)] = fill or 0.0
        return np.ascontiguousarray(out)

    def columns(matrix: np.ndarray | None) -> np.ndarray | None:
        if matrix is None:
            return None
        return np.ascontiguousarray(np.hstack([matrix, np.zeros((matrix.shape[0], ships))]))

    arrays["mass"] = padded(arrays["mass"], [scenario.ship_virtual_mass(k) for k in range(ships)])
    for name in ("stiffness", "damping", "kernel"):
        arrays[name] = padded(arrays[name])
    for name in ("output_displacement", "output_velocity"):
        arrays[name] = columns(arrays[name])
    arrays["nonlinear"] = [
        dataclasses.replace(s, map=np.concatenate([s.map, np.zeros(ships)]))
        for s in arrays["nonlinear"]
    ]
    with_springs(arrays, [ship_contact(structure, scenario, k) for k in range(ships)])


def model_arrays(structure: Structure, scenario: Scenario) -> dict[str, Any]:
    """The system on the structure's free DOFs, then a DOF for each ``[[ship]]``, as
    the engine and the numpy reference take it: ``mass`` (``M + A_inf``),
    ``stiffness``, ``damping``, ``kernel`` over the scenario's memory at its ``dt``,
    the connector-force output matrices (``None`` without connectors), and the links'
    nonlinear springs (``nonlinear``, see :meth:`~vlfs.structure.Structure.springs`),
    then the fenders' and the ships' contacts, with their output ``output_springs``; the linear
    matrices leave the springs' directions out."""
    free = structure.free
    pick = np.ix_(free, free)
    d, e = structure.connector_output(springs_apart=True)
    links = structure.springs()
    springs = [dataclasses.replace(s.spring, map=s.spring.map[free]) for s in links]
    q = structure.spring_output(links)
    lags = scenario.solver.memory_lags(scenario.time.dt)
    contiguous = np.ascontiguousarray
    arrays = dict(
        mass=contiguous((structure.rigid_mass() + structure.added_mass_inf())[pick]),
        stiffness=contiguous(structure.restoring(springs_apart=True)[pick]),
        damping=contiguous(structure.damping(springs_apart=True)[pick]),
        kernel=contiguous(structure.kernel(lags)[:, free][:, :, free]),
        output_displacement=contiguous(d[:, free]) if d.size else None,
        output_velocity=contiguous(e[:, free]) if e.size else None,
        nonlinear=springs,
        output_springs=contiguous(q) if springs and q.size else None,
    )
    with_fenders(arrays, structure, scenario)
    with_ships(arrays, structure, scenario)
    return arrays


@dataclass(frozen=True)
class ScenarioModel:
    """A single-heading scenario, its RMFC ``structure``, the ``arrays`` of
    :func:`model_arrays`, its radiation ``fit`` (a state-space fit, or ``None`` for the
    convolution) and the ``engine`` model made of them."""

    scenario: Scenario
    structure: Structure
    arrays: dict[str, np.ndarray | None]
    fit: StateSpace | None
    engine: engine.Model

    @classmethod
    def of(cls, scenario: Scenario, *, memory_block: int | None = None) -> ScenarioModel:
        """The model of ``scenario`` (its structure built, its memory fitted if asked);
        ``memory_block`` sets how the engine evaluates the memory sum (None: chosen
        from the memory, see :class:`vlfs.engine.Model`)."""
        structure = scenario.structure()
        arrays = model_arrays(structure, scenario)
        fit = radiation_fit(scenario, arrays["kernel"])
        system = {k: v for k, v in arrays.items() if k not in ("mass", "stiffness")}
        model = engine.Model(
            arrays["mass"],
            arrays["stiffness"],
            scenario.time.dt,
            **system,
            state_space=fit,
            scheme=scenario.solver.scheme_value(),
            memory_block=memory_block,
        )
        return cls(scenario, structure, arrays, fit, model)

    @property
    def free(self) -> np.ndarray:
        """The structure's free DOFs (global numbering): the engine's first DOFs, in
        order, before the ships'."""
        return self.structure.free

    def wave_force(self, t: np.ndarray, waves: WaveComponents) -> np.ndarray:
        """Ramped excitation (n_t, n) in N and N m of ``waves`` at times ``t`` (s), on
        every DOF of the engine (zero on the ships')."""
        phasors = self.structure.wave_phasors(waves)
        force = np.zeros((t.size, self.structure.n_dof))
        rows = max(1, min(4096, WAVE_CHUNK // (16 * waves.omega.size)))  # bounded memory
        for start in range(0, t.size, rows):
            chunk = t[start : start + rows]
            turned = np.exp(1j * np.outer(chunk, waves.omega))
            force[start : start + chunk.size] = weighted_sum(
                turned.real, phasors.real
            ) - weighted_sum(turned.imag, phasors.imag)
        ramped = force * ramp_factor(t, self.scenario.time.ramp)[:, None]
        return self.on_engine_dofs(ramped[:, self.free])

    def impact_force(self, t: np.ndarray) -> np.ndarray:
        """Generalized force (n_t, n) of the scenario's impacts at times ``t`` (s)."""
        force = self.structure.impact_force(self.scenario.impact_loads(), t)
        return self.on_engine_dofs(force[:, self.free])

    def harmonics(self, waves: WaveComponents) -> tuple[np.ndarray, np.ndarray]:
        """``waves``' frequencies (n_c,) rad/s and complex force amplitudes
        ``a_j exp(i phi_j) X_j`` (n_c, n) N, phases referred to the origin."""
        return waves.omega, self.on_engine_dofs(self.structure.wave_phasors(waves)[:, self.free])

    def on_engine_dofs(self, values: np.ndarray) -> np.ndarray:
        """``values`` (..., n_free) on the engine's DOFs: the ships' (no wave or impact
        force on them) zero."""
        ships = len(self.scenario.ships)
        if not ships:
            return np.ascontiguousarray(values)
        out = np.zeros((*values.shape[:-1], values.shape[-1] + ships), dtype=values.dtype)
        out[..., : values.shape[-1]] = values
        return out

    def fender_springs(self) -> list[range]:
        """Per ``[[fender]]``, the engine's springs it is made of (after the links'):
        its normal, then with friction its two tangents."""
        ranges, at = [], len(self.structure.springs())
        for fender in self.scenario.fenders:
            count = 3 if fender.friction > 0.0 else 1
            ranges.append(range(at, at + count))
            at += count
        return ranges

    def ship_springs(self) -> range:
        """The engine's springs that are the ``[[ship]]`` contacts, the last ones."""
        n = self.engine.n_springs
        return range(n - len(self.scenario.ships), n)

    def initial_velocity(self) -> np.ndarray | None:
        """The engine's DOFs' velocity at t = 0 (m/s): the ships' speeds along their
        courses, the structure at rest; ``None`` without ships."""
        if not self.scenario.ships:
            return None
        velocity = np.zeros(self.free.size + len(self.scenario.ships))
        velocity[self.free.size :] = [s.speed for s in self.scenario.ships]
        return velocity

    def attributes(self) -> dict[str, Any]:
        """Result attributes naming the scheme and the radiation model (and the fit's
        size and errors)."""
        return {
            "scheme": self.scenario.solver.scheme,
            "memory_s": float(self.scenario.solver.memory_lags(self.scenario.time.dt)[-1]),
            **radiation_attributes(self.scenario, self.fit),
        }
