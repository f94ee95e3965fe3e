"""The rigid-module flexible-connector (RMFC) model: modules, connectors, moorings.

N rigid modules have 6 DOF each (global DOF ``6 m + r``: mode ``r`` of module
``m``, modes surge, sway, heave, roll, pitch, yaw, about the module's
reference point ``O_m`` = its position plus its database body's reference
point). A point ``P`` of module ``m`` moves by ``u = xi + theta x (P - O_m)``
(small rotations), i.e. ``u = G(P - O_m) q_m`` with ``G(r) = [I, -[r]x]``.

Connectors are linear springs and dashpots in the global x, y, z directions
between two modules at a point. Sign convention: a connector's force is the
force the *first* module of ``between`` exerts on the *second*,
``F = -k (u_b - u_a) - c (u_b' - u_a')`` (N): positive x when the second module
is pulled toward +x. Moorings and fenders are springs and dashpots from a
module point to the ground.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .hydro import HydroDB
from .hydro.retardation import fold_tail
from .impact_loads import Impact
from .sea import WaveComponents, wavenumber


def skew(r: np.ndarray) -> np.ndarray:
    """``[r]x``: ``skew(r) @ v == cross(r, v)``."""
    x, y, z = r
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def point_motion(r: np.ndarray) -> np.ndarray:
    """``G(r)`` (3 x 6): displacement of a point at ``r`` from the reference point."""
    return np.hstack([np.eye(3), -skew(np.asarray(r, dtype=float))])


def rigid_body_mass(mass: float, center_of_gravity: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """6 x 6 mass matrix about the reference point of a body of ``mass`` (kg) whose
    centre of gravity is at ``center_of_gravity`` (m, from the reference point)
    and whose inertia tensor about the centre of gravity is ``inertia`` (kg m^2)."""
    s = skew(center_of_gravity)
    return np.block([[mass * np.eye(3), -mass * s], [mass * s, inertia - mass * s @ s]])


def gravity_stiffness(mass: float, center_of_gravity: np.ndarray, g: float) -> np.ndarray:
    """The weight's restoring terms (WAMIT's convention, about the reference point):
    ``C44 = C55 = -m g z_G``, ``C46 = m g x_G``, ``C56 = m g y_G`` (N m/rad)."""
    x, y, z = center_of_gravity
    c = np.zeros((6, 6))
    c[3, 3] = c[4, 4] = -mass * g * z
    c[3, 5] = mass * g * x
    c[4, 5] = mass * g * y
    return c


@dataclass(frozen=True)
class Module:
    """A rigid module.

    ``position`` (m): where the origin of its database frame sits in the global
    frame (z = 0 at the still-water line). ``center_of_gravity`` (m) is in the
    module's own (database) frame; ``inertia`` (kg m^2, 3 x 3) is about it.
    ``body`` is its body in a multi-body database; ``fixed`` lists DOFs (0-5)
    held at zero.
    """

    name: str
    position: np.ndarray
    mass: float
    center_of_gravity: np.ndarray
    inertia: np.ndarray
    body: int = 0
    fixed: tuple[int, ...] = ()


@dataclass(frozen=True)
class Connector:
    """Linear springs and dashpots between two modules (indices ``modules``) at the
    global point ``position`` (m): ``stiffness`` (N/m) and ``damping`` (N s/m) per
    global direction x, y, z."""

    name: str
    modules: tuple[int, int]
    position: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class Mooring:
    """Linear springs and dashpots from the global point ``position`` (m) of module
    ``module`` (index) to the ground: ``stiffness`` (N/m) and ``damping`` (N s/m)
    per global direction x, y, z."""

    name: str
    module: int
    position: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray = field(default_factory=lambda: np.zeros(3))


#: Share of a sea's variance outside the database's frequencies that is warned about.
OUTSIDE_WARNING = 1e-3


class Structure:
    """Global matrices of the RMFC model built on a hydrodynamic database."""

    def __init__(
        self,
        hydro: HydroDB,
        modules: Sequence[Module],
        connectors: Sequence[Connector] = (),
        moorings: Sequence[Mooring] = (),
        *,
        interaction: bool = False,
        gravity_in_stiffness: bool | None = None,
        remove_spikes: bool = False,
        fold_memory_tail: bool = True,
    ) -> None:
        self.hydro = hydro
        self.modules = list(modules)
        self.connectors = list(connectors)
        self.moorings = list(moorings)
        self.interaction = interaction
        self.remove_spikes = remove_spikes
        self.fold_memory_tail = fold_memory_tail
        self.gravity_in_stiffness = (
            hydro.gravity_in_stiffness if gravity_in_stiffness is None else gravity_in_stiffness
        )
        n_bodies = len(hydro.body_names)
        for module in self.modules:
            if not 0 <= module.body < n_bodies:
                raise InputError(
                    f"module {module.name!r}: body {module.body} is not in the "
                    f"database, which has {n_bodies} body(ies)"
                )
        if interaction and len({m.body for m in self.modules}) < len(self.modules):
            raise InputError(
                "interaction = true needs a multi-body database with one body per module"
            )
        self.n_dof = 6 * len(self.modules)
        points = hydro["reference_point"]
        self.reference_points = np.array(
            [np.asarray(m.position, dtype=float) + points[m.body] for m in self.modules]
        )
        fixed = {6 * k + d for k, m in enumerate(self.modules) for d in m.fixed}
        self.free = np.array([k for k in range(self.n_dof) if k not in fixed], dtype=int)

    # --- hydrodynamic blocks ----------------------------------------------------

    def _hydro_blocks(self, matrices: np.ndarray) -> np.ndarray:
        """Database matrices ``(..., 6B, 6B)`` placed on the global DOFs ``(..., 6N, 6N)``:
        each module's own block, and with ``interaction`` the coupling blocks too."""
        out = np.zeros(matrices.shape[:-2] + (self.n_dof, self.n_dof), dtype=matrices.dtype)
        for a, ma in enumerate(self.modules):
            for b, mb in enumerate(self.modules):
                if a == b or self.interaction:
                    out[..., 6 * a : 6 * a + 6, 6 * b : 6 * b + 6] = matrices[
                        ..., 6 * ma.body : 6 * ma.body + 6, 6 * mb.body : 6 * mb.body + 6
                    ]
        return out

    def rigid_mass(self) -> np.ndarray:
        """Structural mass matrix (6N x 6N) about each module's reference point."""
        m = np.zeros((self.n_dof, self.n_dof))
        for k, module in enumerate(self.modules):
            cog = np.asarray(module.center_of_gravity) - self.hydro["reference_point"][module.body]
            m[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = rigid_body_mass(
                module.mass, cog, module.inertia
            )
        return m

    def added_mass_inf(self) -> np.ndarray:
        """``A_inf`` (6N x 6N), symmetrised: BEM and fitted values are symmetric only
        to their accuracy, and the stepper needs a symmetric mass; an asymmetry
        above 1% of the largest entry is reported."""
        a = self._hydro_blocks(self.hydro["added_mass_inf"])
        gap = np.max(np.abs(a - a.T))
        if gap > 0.01 * np.max(np.abs(a)):
            warnings.warn(
                f"{self.hydro.dataset.attrs.get('source', 'database')}: added_mass_inf "
                f"is asymmetric by {gap:.3g} (largest entry {np.max(np.abs(a)):.3g})",
                stacklevel=2,
            )
        return 0.5 * (a + a.T)

    def added_mass(self, index: np.ndarray | slice = slice(None)) -> np.ndarray:
        """``A(omega)`` at the database frequencies ``index``, (n_w, 6N, 6N)."""
        return self._hydro_blocks(self.hydro["added_mass"][index])

    def radiation_damping(self, index: np.ndarray | slice = slice(None)) -> np.ndarray:
        return self._hydro_blocks(self.hydro["damping"][index])

    def kernel(self, t: np.ndarray) -> np.ndarray:
        """Retardation kernel on the global DOFs at ``t`` (0, dt, 2 dt, ... s), (n_t, 6N,
        6N); with ``remove_spikes``, from damping cleared of isolated irregular-frequency
        spikes; with ``fold_memory_tail``, with the truncated tail's integral folded back
        (:func:`vlfs.hydro.retardation.fold_tail`) so that drift modes do not grow
        (kernels of fewer than 5 samples have no tail to fold and are left as they are)."""
        t = np.asarray(t, dtype=float)
        kernel = self._hydro_blocks(self.hydro.retardation(t, remove_spikes=self.remove_spikes))
        if not self.fold_memory_tail or t.size < 5:
            return kernel
        dt = t[1] - t[0]
        if t[0] != 0.0 or not np.allclose(np.diff(t), dt, rtol=1e-9, atol=0.0):
            raise InputError("kernel times must be 0, dt, 2 dt, ... to fold the memory's tail")
        return fold_tail(kernel, dt)

    def restoring(self) -> np.ndarray:
        """Hydrostatics (plus the weight's terms where the database leaves them
        out), connectors and moorings: the stiffness ``C`` (6N x 6N)."""
        c = self._hydro_blocks(self.hydro["hydrostatic_stiffness"])
        if not self.gravity_in_stiffness:
            for k, module in enumerate(self.modules):
                cog = (
                    np.asarray(module.center_of_gravity)
                    - self.hydro["reference_point"][module.body]
                )
                c[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] += gravity_stiffness(
                    module.mass, cog, self.hydro.g
                )
        return c + self._link_matrix("stiffness")

    def damping(self) -> np.ndarray:
        """Linear damping of connectors and moorings (6N x 6N)."""
        return self._link_matrix("damping")

    # --- links ---------------------------------------------------------------------

    def stretch(self, link: Connector | Mooring) -> np.ndarray:
        """``L`` (3 x 6N): a connector's relative displacement ``u_b - u_a``, or a
        mooring's displacement ``u``, at its point as a function of the global DOFs."""
        out = np.zeros((3, self.n_dof))
        ends = link.modules if isinstance(link, Connector) else (link.module,)
        for k, m in enumerate(ends):
            g = point_motion(np.asarray(link.position) - self.reference_points[m])
            out[:, 6 * m : 6 * m + 6] += (-1.0 if len(ends) == 2 and k == 0 else 1.0) * g
        return out

    def _link_matrix(self, kind: str) -> np.ndarray:
        total = np.zeros((self.n_dof, self.n_dof))
        links: list[Connector | Mooring] = [*self.connectors, *self.moorings]
        for link in links:
            lmat = self.stretch(link)
            total += lmat.T @ np.diag(getattr(link, kind)) @ lmat
        return total

    def connector_output(self) -> tuple[np.ndarray, np.ndarray]:
        """``D``, ``E`` (3 n_connectors x 6N) of the connector forces ``y = D x + E v``,
        rows connector-major (x, y, z of the first connector, then the next)."""
        d = [-np.diag(c.stiffness) @ self.stretch(c) for c in self.connectors]
        e = [-np.diag(c.damping) @ self.stretch(c) for c in self.connectors]
        empty = np.zeros((0, self.n_dof))
        return (np.vstack(d) if d else empty), (np.vstack(e) if e else empty)

    def point_load(self, module: int, position: np.ndarray, force: np.ndarray) -> np.ndarray:
        """Generalized force (6N,) of a force vector (N) at a global point:
        the force plus its moment about the module's reference point."""
        out = np.zeros(self.n_dof)
        out[6 * module : 6 * module + 6] = point_motion(
            np.asarray(position) - self.reference_points[module]
        ).T @ np.asarray(force, dtype=float)
        return out

    def impact_force(self, impacts: Sequence[Impact], t: np.ndarray) -> np.ndarray:
        """Generalized force (n_t, 6N) of ``impacts`` at the times ``t`` (s)."""
        force = np.zeros((np.size(t), self.n_dof))
        for impact in impacts:
            load = self.point_load(impact.module, impact.position, impact.force)
            force += np.outer(impact.factor(t), load)
        return force

    # --- waves -------------------------------------------------------------------

    def wave_phasors(self, waves: WaveComponents) -> np.ndarray:
        """``a_j exp(i phi_j) X_j`` (n_c, 6N): each component's complex force amplitude
        (N, N m), the phase referred to the global origin.

        Components above the database's last frequency get no excitation, those below
        its first take the first's; when either holds more than ``OUTSIDE_WARNING``
        of the sea's variance, a warning says how much."""
        self._warn_outside(waves)
        phasors = np.empty((waves.omega.size, self.n_dof), dtype=complex)
        for heading in np.unique(waves.heading):
            pick = waves.heading == heading
            phasors[pick] = self.excitation(waves.omega[pick], float(heading))
        return phasors * waves.complex_amplitude()[:, None]

    def _warn_outside(self, waves: WaveComponents) -> None:
        known = self.hydro.omega
        variance = waves.amplitude**2 / 2
        total = variance.sum()
        where = self.hydro.dataset.attrs.get("source") or "database"
        for outside, text in (
            (
                waves.omega > known[-1],
                f"above the database's last frequency {known[-1]:g} "
                "rad/s, where they get no excitation",
            ),
            (
                waves.omega < known[0],
                f"below the database's first frequency {known[0]:g} "
                "rad/s, where they take its excitation",
            ),
        ):
            share = variance[outside].sum() / total if total > 0 else 0.0
            if share > OUTSIDE_WARNING:
                warnings.warn(
                    f"{where}: {share:.2%} of the sea's variance is in {outside.sum()} of "
                    f"its {waves.omega.size} components {text}",
                    stacklevel=3,
                )

    def excitation(self, omega: np.ndarray, heading: float) -> np.ndarray:
        """Wave excitation (n_w, 6N) per metre of amplitude at ``omega`` (rad/s), one
        ``heading`` (deg), the phase referred to the global origin: each module's
        database force times ``exp(-i k (x cos b + y sin b))`` at its position."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        table = self.hydro.excitation_at(omega, heading)
        k = wavenumber(omega, self.hydro.g, self.hydro.water_depth)
        direction = np.array([np.cos(np.deg2rad(heading)), np.sin(np.deg2rad(heading))])
        out = np.empty((omega.size, self.n_dof), dtype=complex)
        for m, module in enumerate(self.modules):
            shift = np.exp(-1j * k * (np.asarray(module.position, dtype=float)[:2] @ direction))
            out[:, 6 * m : 6 * m + 6] = (
                table[:, 6 * module.body : 6 * module.body + 6] * shift[:, None]
            )
        return out
