"""Scenario files (TOML): a structure, a sea, impacts, time and solver settings.

Each table is a frozen dataclass below whose keys are declared once
(:func:`vlfs.declarations.key`: kind, default, unit, range, description); the
key reference (``vlfs schema``, ``docs/scenario.md``) is written from them.
An unknown or malformed key is an :class:`~vlfs.errors.InputError` naming the
file, the line, the table and the key. See ``examples/paper.toml`` for a
complete, commented scenario.

Positions: a module's ``position``, and connector, mooring and impact
``position``\\ s, are in the global frame (z up from the still-water line); a
module's ``center_of_gravity`` is in its own (database) frame. A relative
``[hydro] file`` is taken from the scenario file's folder.
"""

from __future__ import annotations

import dataclasses
import functools
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import tomli_w
from scipy.integrate import trapezoid

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from . import builtin_scenarios
from .declarations import (
    AddedMass,
    Boolean,
    DatabaseAddedMass,
    Declaration,
    Headings,
    Integer,
    Laws,
    Names,
    Number,
    Table,
    Text,
    Vector,
    Where,
    given,
    key,
    key_lines,
    parse_table,
    table_lines,
)
from .engine import SCHEMES, Scheme, scheme_from_name
from .errors import InputError
from .fatigue import FatigueTable, check_connectors
from .hydro import DOF_NAMES, HydroDB, read_hydro
from .hydro.files import WAMIT_SUFFIXES
from .hydro.statespace import DEFAULT_TOLERANCE
from .impact_loads import SHAPES, Impact
from .nonlinear import Law, law_from
from .sea import (
    FREQUENCY_CHOICES,
    WaveComponents,
    irregular_sea,
    jonswap,
    pierson_moskowitz,
    regular_wave,
)
from .site import SiteTable
from .structure import Connector, Module, Mooring, Structure

#: ``[solver] radiation``: the exact (truncated) convolution or a state-space fit of it.
RADIATION_CHOICES = ("convolution", "state-space")
SPECTRA = ("jonswap", "pm", "regular")
#: Fewer steps than these per (peak) period of the sea, or over an impact, are warned about.
STEPS_PER_PERIOD = 20
STEPS_PER_IMPACT = 10
#: A point farther than this many times its module's largest radius of gyration from
#: the module's position is warned about.
FAR_POINT = 5.0
#: Largest ``k dt^2 / m`` of a spring on a module of mass ``m`` (kg): beyond it the
#: iteration matrix ``M + beta dt^2 K`` holds ``M`` below double precision's reach.
STIFFNESS_LIMIT = 1e12
T = TypeVar("T")


@dataclass(frozen=True, kw_only=True)
class HydroTable(Declaration):
    """``[hydro]``: the hydrodynamic database and how to read it."""

    TABLE: ClassVar[str] = "hydro"

    file: str = key(
        Text(),
        "the database: `builtin:paper-module`, a NEMOH result folder, a Capytaine or "
        "vlfs `.nc` file, or WAMIT `.1`/`.3`/`.hst` files (or their common stem); a "
        "relative path is taken from the scenario file's folder",
    )
    interaction: bool = key(
        Boolean(),
        "couple the modules through the database's interaction blocks (a multi-body "
        "database with one body per module)",
        default=False,
    )
    gravity_in_stiffness: bool | None = key(
        Boolean(),
        "whether the database's hydrostatic stiffness already holds the weight's roll and "
        "pitch terms `-m g z_G`; when false vlfs adds them from each module's mass and "
        "centre of gravity",
        default=None,
        default_text="the database's own (Capytaine: true, WAMIT: false)",
    )
    weight_matches_modules: bool = key(
        Boolean(),
        "for a database whose stiffness holds the weight terms but that records no mass "
        "matrix: states that those terms are of the modules' own mass and centre of "
        "gravity (vlfs cannot check it); without it such a database is refused",
        default=False,
    )
    rho: float | None = key(
        Number(positive=True),
        "water density, to scale WAMIT's non-dimensional files",
        unit="kg/m^3",
        default=None,
        default_text="`1025` (WAMIT)",
    )
    g: float | None = key(
        Number(positive=True),
        "acceleration of gravity, to scale WAMIT's non-dimensional files",
        unit="m/s^2",
        default=None,
        default_text="`9.81` (WAMIT)",
    )
    water_depth: float | None = key(
        Number(positive=True),
        "water depth of a WAMIT database",
        unit="m",
        default=None,
        default_text="deep water",
    )
    remove_spikes: bool = key(
        Boolean(),
        "clear isolated irregular-frequency spikes from the damping before the kernel is made",
        default=False,
    )
    reference_points: tuple[tuple[float, ...], ...] | None = key(
        Table(3, "[x, y, z] points (m), one per body", rows=1),
        "each body's reference point in the database frame, where the file does not "
        "record it (Capytaine exports, WAMIT)",
        unit="m",
        default=None,
        default_text="the file's, else the origin",
    )

    def reader_options(self) -> dict[str, Any]:
        """The options given that go to the database's reader."""
        names = ("rho", "g", "water_depth", "reference_points")
        return {n: getattr(self, n) for n in names if getattr(self, n) is not None}


@dataclass(frozen=True, kw_only=True)
class ModuleTable(Declaration):
    """``[[module]]``: a rigid module."""

    TABLE: ClassVar[str] = "module"
    ARRAY: ClassVar[bool] = True

    name: str = key(Text(), "the module's name, unique")
    position: tuple[float, ...] = key(
        Vector(3),
        "where the origin of the module's database frame sits, global frame",
        unit="m",
    )
    mass: float = key(Number(positive=True), "structural mass", unit="kg")
    center_of_gravity: tuple[float, ...] = key(
        Vector(3), "centre of gravity in the module's own (database) frame", unit="m"
    )
    radii_of_gyration: tuple[float, ...] | None = key(
        Vector(3, nonnegative=True),
        "radii of gyration about the centre of gravity in roll, pitch, yaw (give this "
        "or `inertia`)",
        unit="m",
        default=None,
    )
    inertia: tuple[float, ...] | None = key(
        Vector(3, nonnegative=True),
        "moments of inertia about the centre of gravity in roll, pitch, yaw (give this "
        "or `radii_of_gyration`)",
        unit="kg m^2",
        default=None,
    )
    body: int = key(Integer(0), "the module's body in a multi-body database", default=0)
    fixed: tuple[str, ...] = key(
        Names(DOF_NAMES, what="DOF names"), "DOFs held at zero", default=()
    )

    def validate(self, where: Where) -> None:
        if (self.radii_of_gyration is None) == (self.inertia is None):
            raise where.error(None, "needs exactly one of 'radii_of_gyration' and 'inertia'")

    def inertia_matrix(self) -> np.ndarray:
        """The inertia tensor about the centre of gravity (kg m^2, 3 x 3, diagonal)."""
        if self.inertia is not None:
            return np.diag(self.inertia)
        assert self.radii_of_gyration is not None  # validate: one of the two
        return self.mass * np.diag(np.square(self.radii_of_gyration))


def _law_key() -> Any:
    return key(
        Laws(),
        "force-displacement laws replacing `stiffness` in the directions they name, e.g. "
        "`law.x = { displacement = [-2.0, -0.5, 0.5, 2.0], force = [-1.5e8, 0.0, 0.0, "
        "1.5e8] }` (restoring force `k delta`, delta the second point minus the first) or "
        '`law.x = { type = "gap", gap = 0.5 }`; named laws "gap" (`gap`), "tension-only" '
        '(`slack`), "compression-only" (`clearance`), "bilinear" (`stiffness_beyond`, '
        "`yield_displacement`), each with `stiffness` defaulting to the link's; time domain only",
        default=None,
    )


def _breaking_key() -> Any:
    return key(
        Vector(3, nonnegative=True),
        "force magnitudes in x, y, z above which the link breaks: from the step one "
        "direction exceeds its load, it carries nothing in any direction",
        unit="N",
        default=None,
    )


def _release_key() -> Any:
    return key(
        Number(),
        "time from which the link carries nothing (a release, a failure at a chosen instant)",
        unit="s",
        default=None,
    )


class LinkTable(Declaration):
    """What connectors and moorings share: stiffness, damping, laws, breaking and release."""

    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    law: dict[str, dict[str, Any]] | None
    breaking_load: tuple[float, ...] | None
    release_time: float | None

    def laws(self, where: Where) -> dict[int, Law]:
        """The laws by direction index (0-2), built from ``law``; a bad value raises
        :class:`InputError` naming its key."""
        laws = {}
        for direction, spec in (self.law or {}).items():
            d = "xyz".index(direction)
            try:
                laws[d] = law_from(spec, self.stiffness[d])
            except InputError as err:
                raise where.error(f"law.{direction}", str(err)) from None
        return laws

    def validate(self, where: Where) -> None:
        self.laws(where)
        if self.breaking_load is not None and min(self.breaking_load) <= 0:
            raise where.error(
                "breaking_load", f"must be > 0 in every direction, got {list(self.breaking_load)}"
            )


@dataclass(frozen=True, kw_only=True)
class ConnectorTable(LinkTable):
    """``[[connector]]``: springs and dashpots in x, y, z between two modules, linear or
    with force-displacement laws, optionally breaking or released."""

    TABLE: ClassVar[str] = "connector"
    ARRAY: ClassVar[bool] = True

    name: str = key(Text(), "the connector's name")
    between: tuple[str, ...] = key(
        Names(count=2, what="module names"),
        "the two modules it joins; its force is the one the first exerts on the second",
    )
    position: tuple[float, ...] = key(Vector(3), "the joint's point, global frame", unit="m")
    stiffness: tuple[float, ...] = key(
        Vector(3, nonnegative=True), "spring stiffness in global x, y, z", unit="N/m"
    )
    damping: tuple[float, ...] = key(
        Vector(3, nonnegative=True),
        "dashpot damping in global x, y, z",
        unit="N s/m",
        default=(0.0, 0.0, 0.0),
    )
    law: dict[str, dict[str, Any]] | None = _law_key()
    breaking_load: tuple[float, ...] | None = _breaking_key()
    release_time: float | None = _release_key()

    def validate(self, where: Where) -> None:
        super().validate(where)
        if self.between[0] == self.between[1]:
            raise where.error(
                "between", f"a connector cannot join module {self.between[0]!r} to itself"
            )


@dataclass(frozen=True, kw_only=True)
class MooringTable(LinkTable):
    """``[[mooring]]``: springs and dashpots in x, y, z from a module point to the ground,
    linear or with force-displacement laws, optionally breaking or released."""

    TABLE: ClassVar[str] = "mooring"
    ARRAY: ClassVar[bool] = True

    name: str | None = key(
        Text(), "the mooring's name", default=None, default_text='`"mooring K"` (K from 1)'
    )
    module: str = key(Text(), "the moored module")
    position: tuple[float, ...] = key(Vector(3), "the fairlead's point, global frame", unit="m")
    stiffness: tuple[float, ...] = key(
        Vector(3, nonnegative=True), "spring stiffness in global x, y, z", unit="N/m"
    )
    damping: tuple[float, ...] = key(
        Vector(3, nonnegative=True),
        "dashpot damping in global x, y, z",
        unit="N s/m",
        default=(0.0, 0.0, 0.0),
    )
    law: dict[str, dict[str, Any]] | None = _law_key()
    breaking_load: tuple[float, ...] | None = _breaking_key()
    release_time: float | None = _release_key()


@dataclass(frozen=True, kw_only=True)
class SeaTable(Declaration):
    """``[sea]``: an irregular sea (JONSWAP, Pierson-Moskowitz) or a regular wave."""

    TABLE: ClassVar[str] = "sea"

    spectrum: str = key(Text(SPECTRA), "the sea: a spectrum, or one regular wave")
    heading: tuple[float, ...] = key(
        Headings(),
        "direction(s) the waves travel to, counter-clockwise from +x; each heading is a "
        "case of `vlfs run`",
        unit="deg",
    )
    hs: float | None = key(
        Number(positive=True),
        "significant wave height (jonswap, pm)",
        unit="m",
        default=None,
        default_text="required for jonswap and pm",
    )
    tp: float | None = key(
        Number(positive=True),
        "peak period (jonswap, pm)",
        unit="s",
        default=None,
        default_text="required for jonswap and pm",
    )
    gamma: float | None = key(
        Number(positive=True),
        "JONSWAP peak-enhancement factor (jonswap)",
        default=None,
        default_text="`3.3` with jonswap",
    )
    omega_min: float | None = key(
        Number(positive=True),
        "lowest frequency of the components (jonswap, pm)",
        unit="rad/s",
        default=None,
        default_text="required for jonswap and pm",
    )
    omega_max: float | None = key(
        Number(positive=True),
        "highest frequency of the components (jonswap, pm)",
        unit="rad/s",
        default=None,
        default_text="required for jonswap and pm",
    )
    components: int | None = key(
        Integer(1),
        "number of harmonic components (jonswap, pm)",
        default=None,
        default_text="required for jonswap and pm",
    )
    seed: int = key(
        Integer(0),
        "seed of the random phases and frequencies (jonswap, pm); campaign seed i draws "
        "from `SeedSequence(entropy=seed, spawn_key=(i,))`",
        default=0,
    )
    frequencies: str | None = key(
        Text(FREQUENCY_CHOICES),
        "how components are placed: one at random in each of equal bins, at the bin "
        "centres, or in bins of equal energy (jonswap, pm)",
        default=None,
        default_text='`"random"` with jonswap and pm',
    )
    spreading: float | None = key(
        Number(positive=True),
        "the `s` of a cos-2s short-crested sea, each component its own direction (jonswap, pm)",
        default=None,
        default_text="long-crested",
    )
    amplitude: float | None = key(
        Number(positive=True),
        "wave amplitude (regular; give this or `height`)",
        unit="m",
        default=None,
    )
    height: float | None = key(
        Number(positive=True),
        "wave height, twice the amplitude (regular; give this or `amplitude`)",
        unit="m",
        default=None,
    )
    omega: float | None = key(
        Number(positive=True),
        "wave frequency (regular; give this or `period`)",
        unit="rad/s",
        default=None,
    )
    period: float | None = key(
        Number(positive=True),
        "wave period (regular; give this or `omega`)",
        unit="s",
        default=None,
    )
    phase: float | None = key(
        Number(),
        "phase of the regular wave at the origin at t = 0 (regular)",
        unit="rad",
        default=None,
        default_text="`0` with regular",
    )

    def validate(self, where: Where) -> None:
        if self.spectrum == "regular":
            if (self.amplitude is None) == (self.height is None) or (self.omega is None) == (
                self.period is None
            ):
                raise where.error(
                    None, "regular waves need one of amplitude/height and one of omega/period"
                )
        else:
            for name in ("hs", "tp", "omega_min", "omega_max", "components"):
                if getattr(self, name) is None:
                    raise where.error(None, f"{self.spectrum} needs {name!r}")
            assert self.omega_max is not None and self.omega_min is not None
            if self.omega_max <= self.omega_min:
                raise where.error(None, "omega_max must exceed omega_min")
        for name, spectra in SEA_KEYS.items():
            if getattr(self, name) is not None and self.spectrum not in spectra:
                raise where.error(
                    name,
                    f"applies to spectrum = {' or '.join(map(repr, spectra))} "
                    f"(not to {self.spectrum!r})",
                )


#: The ``[sea]`` keys that apply to some spectra only, and those spectra.
SEA_KEYS: dict[str, tuple[str, ...]] = {
    **dict.fromkeys(
        ("hs", "tp", "omega_min", "omega_max", "components", "frequencies", "spreading"),
        ("jonswap", "pm"),
    ),
    "gamma": ("jonswap",),
    **dict.fromkeys(("amplitude", "height", "omega", "period", "phase"), ("regular",)),
}


@dataclass(frozen=True, kw_only=True)
class ImpactTable(Declaration):
    """``[[impact]]``: a prescribed load (a ship collision) at a point of a module."""

    TABLE: ClassVar[str] = "impact"
    ARRAY: ClassVar[bool] = True

    name: str | None = key(
        Text(), "the impact's name", default=None, default_text='`"impact K"` (K from 1)'
    )
    module: str = key(Text(), "the module struck")
    position: tuple[float, ...] = key(
        Vector(3), "the point the force acts at, global frame", unit="m"
    )
    force: tuple[float, ...] = key(
        Vector(3), "the force vector at the shape's factor 1, global x, y, z", unit="N"
    )
    start: float = key(Number(minimum=0.0), "when the load starts", unit="s")
    duration: float = key(Number(positive=True), "how long it lasts", unit="s")
    shape: str = key(
        Text(SHAPES),
        "time shape: constant, a half sine, a triangle peaking at mid-duration, or the "
        "`series` table",
        default="rectangular",
    )
    series: tuple[tuple[float, ...], ...] | None = key(
        Table(2, "[time from the start (s), factor] pairs", rows=2),
        'the factor against time from `start`, linearly interpolated (shape = "series")',
        default=None,
        default_text='required with shape = "series"',
    )

    def validate(self, where: Where) -> None:
        if self.shape == "series" and self.series is None:
            raise where.error(None, "shape = \"series\" needs 'series'")
        if self.shape != "series" and self.series is not None:
            raise where.error("series", f'applies to shape = "series" (not to "{self.shape}")')


@dataclass(frozen=True, kw_only=True)
class FenderTable(Declaration):
    """``[[fender]]``: a compression-only contact at a point of a module, against
    another module or the ground, with regularised Coulomb friction across it."""

    TABLE: ClassVar[str] = "fender"
    ARRAY: ClassVar[bool] = True

    name: str | None = key(
        Text(), "the fender's name", default=None, default_text='`"fender K"` (K from 1)'
    )
    module: str = key(Text(), "the module it pushes")
    against: str | None = key(
        Text(),
        "the module it pushes against",
        default=None,
        default_text="the ground (a quay)",
    )
    position: tuple[float, ...] = key(Vector(3), "its contact point, global frame", unit="m")
    normal: tuple[float, ...] = key(
        Vector(3), "the direction it pushes `module` in, global frame (any length)"
    )
    stiffness: float = key(Number(positive=True), "its stiffness in compression", unit="N/m")
    clearance: float = key(
        Number(minimum=0.0),
        "how far `module` moves against `normal` before the fender touches",
        unit="m",
        default=0.0,
    )
    friction: float = key(
        Number(minimum=0.0), "the Coulomb friction coefficient across it", default=0.0
    )
    slip: float = key(
        Number(positive=True),
        "the sliding speed below which the friction is proportional to it",
        unit="m/s",
        default=0.01,
    )

    def validate(self, where: Where) -> None:
        if not np.any(np.asarray(self.normal) != 0.0):
            raise where.error("normal", "must not be zero")
        if self.against == self.module:
            raise where.error("against", f"must be another module than {self.module!r}")

    def directions(self) -> np.ndarray:
        """Its unit normal and two unit tangents, rows of a right-handed frame: the
        first tangent horizontal (``normal x z``, or ``x`` for a vertical normal)."""
        normal = np.asarray(self.normal, dtype=float)
        normal = normal / np.linalg.norm(normal)
        across = np.cross(normal, [0.0, 0.0, 1.0])
        if np.linalg.norm(across) < 1e-12:
            across = np.array([1.0, 0.0, 0.0])
        first = across / np.linalg.norm(across)
        return np.array([normal, first, np.cross(normal, first)])


@dataclass(frozen=True, kw_only=True)
class ShipTable(Declaration):
    """``[[ship]]``: a striking ship, a rigid body moving along its course, whose
    collision force follows from its momentum and the crushing of its bow."""

    TABLE: ClassVar[str] = "ship"
    ARRAY: ClassVar[bool] = True

    name: str | None = key(
        Text(), "the ship's name", default=None, default_text='`"ship K"` (K from 1)'
    )
    module: str = key(Text(), "the module it strikes")
    position: tuple[float, ...] = key(
        Vector(3), "the point of the module its bow strikes, global frame, at rest", unit="m"
    )
    course: float = key(Number(), "the direction it travels, counter-clockwise from +x", unit="deg")
    speed: float = key(Number(positive=True), "its speed along the course", unit="m/s")
    mass: float = key(Number(positive=True), "its mass (displacement)", unit="kg")
    added_mass: float | DatabaseAddedMass = key(
        AddedMass(),
        "its added mass along the course: a fraction of `mass` (e.g. DNV-RP-C204's for bow "
        'impact), or from a hydrodynamic database of its hull, `{ database = "ship.nc", '
        'frequency = "infinite" }` (or a frequency in rad/s, interpolated between the '
        "database's; 0 for its zero-frequency limit): the horizontal translations of its "
        "added-mass matrix projected on `direction`, the direction of travel in the "
        "database's frame (deg counter-clockwise from its +x, default 0, its surge), "
        "`a_xx cos^2 + 2 a_xy cos sin + a_yy sin^2`; `body` names the body of a "
        "multi-body database, `rho` scales WAMIT's files; a relative path is taken "
        "from the scenario file's folder",
    )
    contact_time: float = key(
        Number(minimum=0.0),
        "when its bow reaches `position` if the module stays put: the run starts with the "
        "bow `speed * contact_time` short of it",
        unit="s",
    )
    crushing: tuple[tuple[float, ...], ...] = key(
        Table(2, "[indentation (m), force (N)] pairs", rows=2),
        "the bow's crushing force against its indentation, from [0, 0], indentation "
        "increasing, force >= 0; extrapolated with its last slope",
    )
    unloading_stiffness: float = key(
        Number(positive=True),
        "the bow's elastic stiffness when the force falls from the deepest indentation "
        "reached (above every slope of `crushing`)",
        unit="N/m",
    )

    def validate(self, where: Where) -> None:
        indentation = [row[0] for row in self.crushing]
        force = [row[1] for row in self.crushing]
        if self.crushing[0] != (0.0, 0.0):
            raise where.error("crushing", f"must start at [0, 0], got {list(self.crushing[0])}")
        if any(b <= a for a, b in zip(indentation, indentation[1:], strict=False)):
            raise where.error("crushing", f"indentation must increase, got {indentation}")
        if any(f < 0.0 for f in force):
            raise where.error("crushing", f"force must be >= 0 (the bow pushes), got {force}")
        slopes = np.diff(force) / np.diff(indentation)
        if self.unloading_stiffness <= slopes.max():
            raise where.error(
                "unloading_stiffness",
                f"= {self.unloading_stiffness:g} N/m must be above every slope of `crushing` "
                f"(its steepest is {slopes.max():g} N/m), so that unloading stays inside it",
            )

    def direction(self) -> np.ndarray:
        """The unit vector of its course, global frame."""
        angle = np.deg2rad(self.course)
        return np.array([np.cos(angle), np.sin(angle), 0.0])

    def gap(self) -> float:
        """How far (m) its bow starts short of ``position``."""
        return self.speed * self.contact_time


@dataclass(frozen=True, kw_only=True)
class TimeTable(Declaration):
    """``[time]``: the record."""

    TABLE: ClassVar[str] = "time"

    duration: float = key(Number(positive=True), "length of the record, from rest", unit="s")
    dt: float = key(Number(positive=True), "time step", unit="s")
    ramp: float = key(
        Number(minimum=0.0),
        "cosine start-up ramp of the wave excitation; statistics start after it",
        unit="s",
        default=0.0,
    )
    output_every: int = key(
        Integer(1),
        "keep every k-th sample in the results of `vlfs run` and `simulate` (every step "
        "is still taken)",
        default=1,
    )

    def samples(self) -> np.ndarray:
        """The sample times ``0, dt, ..., duration`` (s)."""
        return np.arange(round(self.duration / self.dt) + 1) * self.dt


@dataclass(frozen=True, kw_only=True)
class SolverTable(Declaration):
    """``[solver]``: the time integration and the radiation model."""

    TABLE: ClassVar[str] = "solver"

    scheme: str = key(
        Text(tuple(SCHEMES)),
        "time integration: implicit Newmark, implicit generalized-alpha, or WEC-Sim's "
        "explicit RK4 (for comparisons with WEC-Sim; not for campaigns)",
        default="newmark",
    )
    beta: float | None = key(
        Number(positive=True),
        "Newmark's displacement parameter (newmark)",
        default=None,
        default_text="`0.25` with newmark",
    )
    gamma: float | None = key(
        Number(minimum=0.5),
        "Newmark's velocity parameter (newmark)",
        default=None,
        default_text="`0.5` with newmark",
    )
    rho_inf: float | None = key(
        Number(minimum=0.0, maximum=1.0),
        "high-frequency spectral radius (generalized-alpha): modes far above 1/dt decay "
        "by this factor a step",
        default=None,
        default_text="`0.8` with generalized-alpha",
    )
    memory: float = key(
        Number(positive=True),
        "length of the radiation memory (the kernel's truncation)",
        unit="s",
        default=60.0,
    )
    fold_memory_tail: bool = key(
        Boolean(),
        "add the truncated kernel's dropped integral back over the memory's second half, "
        "so drift modes stay neutral",
        default=True,
    )
    radiation: str = key(
        Text(RADIATION_CHOICES),
        "the memory as the exact truncated convolution or a fitted state-space model",
        default="convolution",
    )
    state_space_tolerance: float | None = key(
        Number(positive=True, below=1.0),
        "relative frequency-response error of each kernel entry's fit (state-space)",
        default=None,
        default_text=f"`{DEFAULT_TOLERANCE:g}` with state-space",
    )
    state_space_passive: bool | None = key(
        Boolean(),
        "correct the fit's residues so the memory never feeds energy in (state-space)",
        default=None,
        default_text="true with state-space",
    )

    def validate(self, where: Where) -> None:
        for name, (_, parameters) in SCHEMES.items():
            given = [p for p in parameters if getattr(self, p) is not None]
            if given and name != self.scheme:
                raise InputError(
                    f"{where.place(given[0])}: {where.label} {' and '.join(parameters)} "
                    f'appl{"ies" if len(parameters) == 1 else "y"} to scheme = "{name}" '
                    f'(not to "{self.scheme}")'
                )
        for name in ("state_space_tolerance", "state_space_passive"):
            if getattr(self, name) is not None and self.radiation != "state-space":
                raise where.error(name, 'applies to radiation = "state-space"')

    @property
    def tolerance(self) -> float:
        """The state-space fit's tolerance, given or default."""
        return (
            DEFAULT_TOLERANCE if self.state_space_tolerance is None else self.state_space_tolerance
        )

    @property
    def passive(self) -> bool:
        """Whether the state-space fit is made passive, given or default."""
        return True if self.state_space_passive is None else self.state_space_passive

    def scheme_value(self) -> Scheme:
        """The time-integration scheme with its parameters."""
        return scheme_from_name(self.scheme, beta=self.beta, gamma=self.gamma, rho_inf=self.rho_inf)

    def memory_lags(self, dt: float) -> np.ndarray:
        """Kernel sample times (s): 0 to ``memory`` by ``dt``."""
        return np.arange(round(self.memory / dt) + 1) * dt


#: The tables of a scenario file: (attribute, table class), in the order they are checked.
TABLES: tuple[tuple[str, type[Declaration]], ...] = (
    ("hydro", HydroTable),
    ("modules", ModuleTable),
    ("connectors", ConnectorTable),
    ("moorings", MooringTable),
    ("sea", SeaTable),
    ("impacts", ImpactTable),
    ("fenders", FenderTable),
    ("ships", ShipTable),
    ("time", TimeTable),
    ("solver", SolverTable),
    ("site", SiteTable),
    ("fatigue", FatigueTable),
)
REQUIRED_TABLES = ("hydro", "sea", "time")
#: The tables that are None in a scenario without them (the others take their defaults).
ABSENT_TABLES = ("site", "fatigue")


@functools.lru_cache(maxsize=1)
def _database(path: str, options: tuple[tuple[str, Any], ...], stamp: int) -> HydroDB:
    """The database at ``path`` read with ``options`` as of modification time ``stamp``
    (one at a time: they can be large)."""
    return read_hydro(path, **dict(options))


@functools.lru_cache(maxsize=4)
def _ship_database(path: str, options: tuple[tuple[str, Any], ...], stamp: int) -> HydroDB:
    """A ``[[ship]]``'s hull database at ``path`` read with ``options`` as of
    modification time ``stamp``."""
    return read_hydro(path, **dict(options))


def projected_added_mass(hydro: HydroDB, omega: float, direction: float, body: int = 0) -> float:
    """The added mass (kg) of body ``body`` of ``hydro`` along the horizontal
    direction ``direction`` (deg counter-clockwise from the database's +x) at
    frequency ``omega`` (rad/s; ``inf``: ``added_mass_inf``; 0: ``added_mass_zero``;
    else interpolated linearly between the database's frequencies):
    ``a_xx cos^2 + (a_xy + a_yx) cos sin + a_yy sin^2``.

    Raises
    ------
    InputError
        A frequency outside the database's range, or a zero frequency the database
        has no added mass at, naming the range.
    """
    if np.isinf(omega):
        matrix = hydro["added_mass_inf"]
    elif omega == 0.0:
        if "added_mass_zero" not in hydro.dataset:
            raise InputError(
                "has no zero-frequency added mass (added_mass_zero); give a frequency in "
                f'{hydro.omega[0]:g} .. {hydro.omega[-1]:g} rad/s or "infinite"'
            )
        matrix = hydro["added_mass_zero"]
    else:
        known = hydro.omega
        if not known[0] <= omega <= known[-1]:
            raise InputError(
                f"has frequencies {known[0]:g} .. {known[-1]:g} rad/s, not {omega:g} rad/s "
                '(give one inside, 0 or "infinite")'
            )
        added = hydro["added_mass"]
        matrix = np.array(
            [
                [np.interp(omega, known, added[:, i, j]) for j in range(added.shape[2])]
                for i in range(added.shape[1])
            ]
        )
    block = matrix[6 * body : 6 * body + 2, 6 * body : 6 * body + 2]
    c, s = np.cos(np.deg2rad(direction)), np.sin(np.deg2rad(direction))
    return float(block[0, 0] * c**2 + (block[0, 1] + block[1, 0]) * c * s + block[1, 1] * s**2)


def _given(value: T | None) -> T:
    """A key that the table's checks made sure is given."""
    assert value is not None
    return value


def _frozen(value: Any) -> Any:
    """``value`` with lists made tuples, so it can key a cache."""
    return tuple(map(_frozen, value)) if isinstance(value, (list, tuple)) else value


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A parsed, validated scenario: its tables, and ``text`` (the TOML it was read
    from, or written from its tables when it was changed), ``folder`` (where
    relative paths are taken from) and ``source`` (the file, for messages)."""

    title: str
    hydro: HydroTable
    modules: tuple[ModuleTable, ...]
    connectors: tuple[ConnectorTable, ...]
    moorings: tuple[MooringTable, ...]
    sea: SeaTable
    impacts: tuple[ImpactTable, ...]
    fenders: tuple[FenderTable, ...] = ()
    ships: tuple[ShipTable, ...] = ()
    time: TimeTable
    solver: SolverTable
    site: SiteTable | None = None
    fatigue: FatigueTable | None = None
    text: str = dataclasses.field(repr=False)
    folder: Path
    source: str
    lines: Mapping[tuple[str, int | None], Mapping[str | None, int]] = dataclasses.field(
        default_factory=dict, repr=False, compare=False
    )

    @classmethod
    def from_toml(cls, path: str | Path) -> Scenario:
        """Reads and checks the scenario file ``path`` (``builtin:NAME`` for a shipped
        one, :mod:`vlfs.builtin_scenarios`)."""
        if str(path).startswith(builtin_scenarios.PREFIX):
            path = builtin_scenarios.path_of(str(path))
        path = Path(path)
        try:
            content = path.read_bytes()
        except OSError as err:
            raise InputError(f"{path}: cannot be read: {err}") from None
        try:
            text = content.decode("utf-8")
        except UnicodeDecodeError as err:
            raise InputError(
                f"{path}: not a text file in UTF-8 (byte {err.start} is "
                f"{content[err.start]:#04x}); a scenario is a TOML text file"
            ) from None
        return cls.from_text(text, folder=path.parent, source=str(path))

    @classmethod
    def from_text(cls, text: str, folder: str | Path = ".", source: str = "<scenario>") -> Scenario:
        """Checks the scenario ``text``; ``folder`` is where relative paths are taken
        from, ``source`` names it in messages."""
        try:
            raw = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise InputError(f"{source}: {err}") from None
        return cls.from_mapping(raw, text=text, folder=folder, source=source)

    @classmethod
    def from_mapping(
        cls,
        raw: Mapping[str, Any],
        *,
        text: str,
        folder: str | Path,
        source: str,
        located: bool = True,
    ) -> Scenario:
        """Checks a scenario given as the TOML tables ``raw`` of ``text``; messages give
        the line in ``text`` of what they are about when ``located``."""
        lines = key_lines(text) if located else {}
        table_names = {table.TABLE: attribute for attribute, table in TABLES}
        known = {"title", *table_names}
        top = lines.get(("", None), {})
        for name in raw:
            if name not in known:
                place = f"{source}:{top[name]}" if name in top else source
                raise InputError(
                    f"{place}: unknown top-level key {name!r}; expected {sorted(known)}"
                )
        for name in REQUIRED_TABLES:
            if name not in raw:
                raise InputError(f"{source}: the [{name}] table is missing")
        tables: dict[str, Any] = {}
        for attribute, table in TABLES:
            name = table.TABLE
            if table.ARRAY:
                items = raw.get(name, [])
                if not isinstance(items, list):
                    raise InputError(f"{source}: {name} must be an array of tables [[{name}]]")
                tables[attribute] = tuple(
                    parse_table(table, item, cls._where(source, lines, name, k, item))
                    for k, item in enumerate(items)
                )
            elif name in ABSENT_TABLES and name not in raw:
                tables[attribute] = None
            else:
                where = Where(source, f"[{name}]", table_lines(lines, name, None))
                tables[attribute] = parse_table(table, raw.get(name, {}), where)
        title = raw.get("title", "")
        scenario = cls(
            title=str(title), **tables, text=text, folder=Path(folder), source=source, lines=lines
        )
        scenario._check_references(lines)
        return scenario

    def where(self, table: str, index: int | None = None) -> Where:
        """Where a table (an entry of an array of tables) of this scenario is, for messages."""
        if index is None:
            return Where(self.source, f"[{table}]", table_lines(self.lines, table, None))
        attribute = {t.TABLE: a for a, t in TABLES}[table]
        item = getattr(self, attribute)[index]
        return self._where(self.source, self.lines, table, index, {"name": item.name})

    @staticmethod
    def _where(
        source: str, lines: Mapping[Any, Mapping[str | None, int]], name: str, k: int, item: Any
    ) -> Where:
        label = f"[[{name}]] #{k + 1}"
        if isinstance(item, Mapping) and isinstance(item.get("name"), str):
            label += f" ({item['name']})"
        return Where(source, label, table_lines(lines, name, k))

    # --- cross-table checks ----------------------------------------------------------

    def _check_references(self, lines: Mapping[Any, Mapping[str | None, int]]) -> None:
        src = self.source

        def where(name: str, k: int, item: Any) -> Where:
            return self._where(src, lines, name, k, {"name": item.name})

        if not self.modules:
            raise InputError(f"{src}: needs at least one [[module]]")
        names = [m.name for m in self.modules]
        if len(set(names)) != len(names):
            raise InputError(f"{src}: module names must be unique, got {names}")
        # Each name of a module in another table: (table, index, entry, key, name).
        references: list[tuple[str, int, Any, str, str | None]] = [
            ("connector", k, c, "between", p)
            for k, c in enumerate(self.connectors)
            for p in c.between
        ]
        placed: list[tuple[str, Sequence[Any]]] = [
            ("mooring", self.moorings),
            ("impact", self.impacts),
            ("ship", self.ships),
            ("fender", self.fenders),
        ]
        references += [(t, k, e, "module", e.module) for t, es in placed for k, e in enumerate(es)]
        references += [("fender", k, f, "against", f.against) for k, f in enumerate(self.fenders)]
        for table, k, entry, field, module in references:
            if module is not None and module not in names:
                raise InputError(
                    f"{where(table, k, entry).at(field)}: unknown module {module!r}; "
                    f"modules are {names}"
                )
        for k in range(len(self.ships)):
            self.ship_virtual_mass(k)  # reads a ship's database, refused with its key
        time = Where(src, "[time]", table_lines(lines, "time", None))
        if self.time.dt >= self.time.duration:
            raise time.error(
                "dt", f"({self.time.dt}) must be smaller than duration ({self.time.duration})"
            )
        if self.time.ramp >= self.time.duration:
            raise time.error(
                "ramp",
                f"({self.time.ramp} s) must be shorter than duration ({self.time.duration} s): "
                "the waves would never reach their full height",
            )
        for k, impact in enumerate(self.impacts):
            end = impact.start + impact.duration
            if end > self.time.duration:
                raise where("impact", k, impact).error(
                    None,
                    f"start + duration = {end} s is past the simulated {self.time.duration} s",
                )
        masses = {m.name: m.mass for m in self.modules}
        springs: list[tuple[str, int, ConnectorTable | MooringTable, tuple[str, ...]]] = [
            ("connector", k, c, c.between) for k, c in enumerate(self.connectors)
        ]
        springs += [("mooring", k, m, (m.module,)) for k, m in enumerate(self.moorings)]
        for table, k, spring, ends in springs:
            mass = min(masses[e] for e in ends)
            ratio = max(spring.stiffness) * self.time.dt**2 / mass
            if ratio > STIFFNESS_LIMIT:
                raise where(table, k, spring).error(
                    "stiffness",
                    f"{list(spring.stiffness)} N/m: k dt^2 / m = {ratio:.1e} on the "
                    f"{mass:.3g}-kg module it holds, above {STIFFNESS_LIMIT:.0e}, so the "
                    "iteration matrix would lose the mass to round-off; a spring this stiff "
                    "is rigid: give it a stiffness with k dt^2 / m of 1e6 or less",
                )
        if self.solver.memory < self.time.dt:
            solver = Where(src, "[solver]", table_lines(lines, "solver", None))
            raise solver.error(
                "memory",
                f"({self.solver.memory} s) must be at least [time] dt ({self.time.dt} s)",
            )
        if self.fatigue is not None:
            fatigue = Where(src, "[fatigue]", table_lines(lines, "fatigue", None))
            check_connectors(self.fatigue, [c.name for c in self.connectors], fatigue)
        self._check_spectrum_range(Where(src, "[sea]", table_lines(lines, "sea", None)))
        self._warn_coarse_steps(time, where)
        self._warn_far_points(where)

    def _check_spectrum_range(self, sea: Where) -> None:
        """Refuses an irregular sea whose frequency range holds under half of its
        spectrum's variance, and warns when it leaves out more than 5%."""
        s = self.sea
        if s.spectrum == "regular":
            return
        assert s.hs is not None and s.tp is not None
        assert s.omega_min is not None and s.omega_max is not None
        fine = np.geomspace(1e-3, 50.0 * 2 * np.pi / s.tp, 20001)
        density = (
            jonswap(fine, s.hs, s.tp, 3.3 if s.gamma is None else s.gamma)
            if s.spectrum == "jonswap"
            else pierson_moskowitz(fine, s.hs, s.tp)
        )
        inside = (fine >= s.omega_min) & (fine <= s.omega_max)
        share = trapezoid(np.where(inside, density, 0.0), fine) / trapezoid(density, fine)
        text = (
            f"omega_min .. omega_max = {s.omega_min:g} .. {s.omega_max:g} rad/s holds "
            f"{share:.1%} of the variance of the {s.spectrum} spectrum of tp = {s.tp:g} s "
            f"(peak at {2 * np.pi / s.tp:.3g} rad/s)"
        )
        if share < 0.5:
            raise sea.error(None, f"{text}: widen the range or check tp")
        if share < 0.95:
            warnings.warn(f"{sea.at()} {text}; the sea is that much weaker", stacklevel=4)

    def _warn_coarse_steps(self, time: Where, where: Callable[..., Where]) -> None:
        """Warns when ``dt`` resolves the sea's period or an impact's duration poorly."""
        dt, s = self.time.dt, self.sea
        period = s.tp if s.spectrum != "regular" else s.period or 2 * np.pi / (s.omega or 1.0)
        if period is not None and period / dt < STEPS_PER_PERIOD:
            warnings.warn(
                f"{time.at('dt')} = {dt:g} s gives {period / dt:.1f} steps per "
                f"{'peak ' if s.spectrum != 'regular' else ''}period of the sea ({period:g} s); "
                f"{STEPS_PER_PERIOD} or more resolve the waves",
                stacklevel=4,
            )
        for k, impact in enumerate(self.impacts):
            steps = impact.duration / dt
            if steps < STEPS_PER_IMPACT:
                load = self.impact_loads()[k]
                t = np.arange(round(self.time.duration / dt) + 1) * dt
                sampled = load.factor(t).sum() * dt * float(np.linalg.norm(impact.force))
                fine = np.linspace(impact.start, impact.start + impact.duration, 10001)
                exact = trapezoid(load.factor(fine), fine) * float(np.linalg.norm(impact.force))
                warnings.warn(
                    f"{where('impact', k, impact).at('duration')} = {impact.duration:g} s is "
                    f"{steps:.1f} steps of [time] dt = {dt:g} s; sampled so, its impulse is "
                    f"{sampled:.3g} N s against {exact:.3g} N s: {STEPS_PER_IMPACT} or more "
                    "steps resolve it",
                    stacklevel=4,
                )

    def _warn_far_points(self, where: Callable[..., Where]) -> None:
        """Warns about connector, mooring, impact, ship and fender points far from
        their modules (farther than ``FAR_POINT`` times a module's largest radius of
        gyration)."""
        modules = {m.name: m for m in self.modules}

        def size(m: ModuleTable) -> float:
            inertia = np.diag(m.inertia_matrix())
            return float(np.sqrt(inertia.max() / m.mass))

        placed: list[tuple[str, int, Any, tuple[str, ...]]] = [
            ("connector", k, c, c.between) for k, c in enumerate(self.connectors)
        ]
        placed += [("mooring", k, m, (m.module,)) for k, m in enumerate(self.moorings)]
        placed += [("impact", k, i, (i.module,)) for k, i in enumerate(self.impacts)]
        placed += [("ship", k, i, (i.module,)) for k, i in enumerate(self.ships)]
        placed += [("fender", k, f, (f.module,)) for k, f in enumerate(self.fenders)]
        for table, k, item, ends in placed:
            for end in ends:
                module = modules[end]
                distance = float(np.linalg.norm(np.subtract(item.position, module.position)))
                if distance > FAR_POINT * size(module):
                    warnings.warn(
                        f"{where(table, k, item).at('position')} {list(item.position)} is "
                        f"{distance:.3g} m from module {end!r} (at {list(module.position)}), "
                        f"more than {FAR_POINT:g} times its largest radius of gyration "
                        f"({size(module):.3g} m): is the point global, and on the module?",
                        stacklevel=4,
                    )

    # --- variants ------------------------------------------------------------------------

    @property
    def headings(self) -> list[float]:
        """Wave headings (deg) the scenario asks for."""
        return list(self.sea.heading)

    def with_heading(self, heading: float) -> Scenario:
        """The case of the single wave heading ``heading`` (deg); ``text`` stays the file's."""
        sea = dataclasses.replace(self.sea, heading=(float(heading),))
        return dataclasses.replace(self, sea=sea)

    def without_impacts(self) -> Scenario:
        """The case without impacts and ships; ``text`` stays the file's."""
        return dataclasses.replace(self, impacts=(), ships=())

    def with_keys(self, **tables: Any) -> Scenario:
        """Another scenario: the keys given per table (``time={"duration": 3600.0}``,
        a value of None removes a key) replace this one's, and the result is checked
        as a file would be; its ``text`` is its tables written as TOML. Array tables
        (``module``, ``connector``, ...) are given whole, as lists of tables."""
        raw = self.to_mapping()
        by_name = {table.TABLE: table for _, table in TABLES}
        for name, values in tables.items():
            table = by_name.get(name)
            if table is None:
                raise InputError(f"with_keys: no table {name!r}; tables are {sorted(by_name)}")
            if table.ARRAY:
                raw[table.TABLE] = [dict(v) for v in values]
                continue
            merged = dict(raw.get(table.TABLE, {}))
            for k, v in values.items():
                if v is None:
                    merged.pop(k, None)
                else:
                    merged[k] = list(v) if isinstance(v, tuple) else v
            raw[table.TABLE] = merged
        text = tomli_w.dumps(raw)
        return Scenario.from_mapping(
            tomllib.loads(text), text=text, folder=self.folder, source=self.source, located=False
        )

    def to_mapping(self) -> dict[str, Any]:
        """The scenario as TOML tables: every key given or different from its default."""
        raw: dict[str, Any] = {"title": self.title} if self.title else {}
        for attribute, table in TABLES:
            value = getattr(self, attribute)
            if table.ARRAY:
                if value:
                    raw[table.TABLE] = [given(item) for item in value]
            elif value is not None:
                raw[table.TABLE] = given(value)
        return raw

    def single_heading(self) -> float:
        """The one heading of a single-heading scenario (deg)."""
        if len(self.headings) != 1:
            raise InputError(
                f"{self.source}: [sea] heading lists {self.headings}; pick one with "
                "Scenario.with_heading(deg)"
            )
        return self.headings[0]

    # --- building the model --------------------------------------------------------------

    def hydro_path(self) -> str | Path:
        """The database's path (relative paths from the scenario's folder), or a builtin
        name; a path at which there is no database is an :class:`InputError` naming
        ``[hydro] file`` and the path."""
        file = self.hydro.file
        if file.startswith("builtin:"):
            return file
        return self.database_path(file, self.where("hydro"), "file")

    def database_path(self, file: str, where: Where, key: str) -> Path:
        """The path of the database ``file`` (a relative one from the scenario's
        folder; a WAMIT run by its name without the ``.1`` and ``.3``); a path at
        which there is none is an :class:`InputError` naming ``where``'s ``key``."""
        path = self.folder / file
        wamit = [path.with_suffix(s) for s in WAMIT_SUFFIXES] + [
            Path(f"{path}{s}") for s in WAMIT_SUFFIXES
        ]
        if not path.exists() and not any(p.is_file() for p in wamit):
            raise where.error(
                key,
                f"= {file!r}: no such file or folder, {path.resolve()} (a relative path is "
                "taken from the scenario file's folder)",
            )
        return path

    def load_hydro(self) -> HydroDB:
        """The ``[hydro]`` database (read again only when its file, options or
        modification time change)."""
        path = self.hydro_path()
        options = tuple(sorted((k, _frozen(v)) for k, v in self.hydro.reader_options().items()))
        stamp = Path(path).stat().st_mtime_ns if Path(path).exists() else 0
        return _database(str(path), options, stamp)

    def ship_virtual_mass(self, k: int) -> float:
        """``[[ship]]`` #k's mass with its added mass along its course (kg): ``mass (1 +
        added_mass)`` for a coefficient, ``mass`` plus the database's
        (:func:`projected_added_mass`) for a table; a database that cannot be read, or
        gives no finite added mass >= 0, is an :class:`InputError` naming the file,
        the line and the key."""
        ship = self.ships[k]
        spec = ship.added_mass
        if not isinstance(spec, DatabaseAddedMass):
            return ship.mass * (1.0 + spec)
        where = self.where("ship", k)
        path = self.database_path(spec.database, where, "added_mass.database")
        options = (("rho", spec.rho),) if spec.rho is not None else ()
        stamp = path.stat().st_mtime_ns if path.exists() else 0
        try:
            hydro = _ship_database(str(path), options, stamp)
        except InputError as err:
            raise where.error("added_mass.database", f"= {spec.database!r}: {err}") from None
        bodies = hydro.body_names
        if spec.body is None and len(bodies) > 1:
            raise where.error(
                "added_mass.body", f"is needed: {spec.database!r} has bodies {bodies}"
            )
        if spec.body is not None and spec.body not in bodies:
            raise where.error(
                "added_mass.body",
                f"= {spec.body!r} is not in {spec.database!r}, whose bodies are {bodies}",
            )
        body = 0 if spec.body is None else bodies.index(spec.body)
        try:
            added = projected_added_mass(hydro, spec.frequency, spec.direction, body)
        except InputError as err:
            raise where.error("added_mass.frequency", f"{spec.database!r} {err}") from None
        if not (np.isfinite(added) and added >= 0.0):
            raise where.error(
                "added_mass",
                f"{spec.database!r} gives {added:g} kg along direction {spec.direction:g} deg: "
                "an added mass must be finite and >= 0",
            )
        return ship.mass + added

    def _link_behaviour(self, table: str, k: int, link: LinkTable) -> dict[str, Any]:
        """A connector's or mooring's laws, breaking loads and release time, as
        :class:`~vlfs.structure.Connector` and :class:`~vlfs.structure.Mooring` take them."""
        breaking = link.breaking_load
        return dict(
            laws=link.laws(self.where(table, k)),
            breaking_load=None if breaking is None else np.array(breaking),
            release_time=link.release_time,
        )

    def nonlinear_links(self) -> list[str]:
        """``source:line: [[connector]] #k (name) law`` of every link with a law, the
        places a linear (frequency-domain) analysis cannot take."""
        places = []
        for table, links in (("connector", self.connectors), ("mooring", self.moorings)):
            for k, link in enumerate(links):
                if link.law:
                    places.append(self.where(table, k).at("law"))
        places += [self.where("ship", k).at("crushing") for k in range(len(self.ships))]
        places += [self.where("fender", k).at() for k in range(len(self.fenders))]
        return places

    def require_linear(self, analysis: str) -> None:
        """Refuses a scenario with force-displacement laws for ``analysis`` (``vlfs
        rao``, ...), which solves the linear model in the frequency domain; breaking
        loads and release times are left out (the intact structure is linear)."""
        places = self.nonlinear_links()
        if places:
            raise InputError(
                f"{places[0]}: {analysis} solves the linear model in the frequency domain, "
                f"and {len(places)} link(s) or ship(s) have force-displacement laws; run "
                "the time domain (vlfs run, vlfs montecarlo), or give those directions a "
                "linear `stiffness` instead"
            )

    def structure(self, hydro: HydroDB | None = None) -> Structure:
        """The RMFC model on the ``[hydro]`` database; every ``[sea] heading``
        (and every spread direction's mean) must lie within the database's headings."""
        hydro = self.load_hydro() if hydro is None else hydro
        bodies = len(hydro.body_names)
        for k, m in enumerate(self.modules):
            if m.body >= bodies:
                raise self.where("module", k).error(
                    "body", f"= {m.body} is not in the database, which has {bodies} body(ies)"
                )
        for heading in self.headings:
            try:
                hydro.heading_weights(heading)
            except InputError as err:
                raise InputError(f"{self.source}: [sea] heading: {err}") from None
        index = {m.name: k for k, m in enumerate(self.modules)}
        modules = [
            Module(
                m.name,
                np.array(m.position),
                m.mass,
                np.array(m.center_of_gravity),
                m.inertia_matrix(),
                m.body,
                tuple(DOF_NAMES.index(d) for d in m.fixed),
            )
            for m in self.modules
        ]
        connectors = [
            Connector(
                c.name,
                (index[c.between[0]], index[c.between[1]]),
                np.array(c.position),
                np.array(c.stiffness),
                np.array(c.damping),
                **self._link_behaviour("connector", k, c),
            )
            for k, c in enumerate(self.connectors)
        ]
        moorings = [
            Mooring(
                m.name or f"mooring {k + 1}",
                index[m.module],
                np.array(m.position),
                np.array(m.stiffness),
                np.array(m.damping),
                **self._link_behaviour("mooring", k, m),
            )
            for k, m in enumerate(self.moorings)
        ]
        structure = Structure(
            hydro,
            modules,
            connectors,
            moorings,
            interaction=self.hydro.interaction,
            gravity_in_stiffness=self.hydro.gravity_in_stiffness,
            remove_spikes=self.hydro.remove_spikes,
            fold_memory_tail=self.solver.fold_memory_tail,
        )
        self._check_weight_terms(structure)
        unstable = structure.static_instability()
        if unstable is not None:
            k, dof, restoring = unstable
            module = self.modules[k]
            raise self.where("module", k).error(
                "center_of_gravity",
                f"{list(module.center_of_gravity)} m: the structure is statically unstable in "
                f"{DOF_NAMES[dof]}, most of all module {module.name!r} (restoring "
                f"{restoring:.3g} N m/rad); with its centre of gravity this high, the weight "
                "overturns it: lower the centre of gravity or check the database's hydrostatics",
            )
        return structure

    def _check_weight_terms(self, structure: Structure) -> None:
        """Refuses a database whose stiffness holds the weight terms of mass properties
        it does not record, unless ``[hydro] weight_matches_modules`` says they are the
        modules' own: vlfs could not replace them by the modules'."""
        if not structure.gravity_in_stiffness or self.hydro.weight_matches_modules:
            return
        for module, declared in zip(structure.modules, self.modules, strict=True):
            if structure.database_mass(module.body) is not None:
                continue
            raise self.where("hydro").error(
                "file",
                f"{self.hydro.file!r}: its hydrostatic stiffness holds the weight terms "
                f"(gravity_in_stiffness) of a mass and centre of gravity it does not record "
                f"(no mass matrix for body {module.body}), so module {declared.name!r}'s own "
                f"(mass {declared.mass:g} kg, centre of gravity "
                f"{list(declared.center_of_gravity)} m) cannot take their place: use a "
                "database that records its mass matrix (Capytaine: the body's inertia "
                "matrix; WAMIT: the .mmx file), or a buoyancy-only stiffness with "
                "`gravity_in_stiffness = false`, or, if the database was built for exactly "
                "these mass properties, say so with `weight_matches_modules = true`",
            )

    def waves(self, seed: int | np.random.SeedSequence | None = None) -> WaveComponents:
        """The sea's components for the scenario's single heading; ``seed``
        (default: ``[sea] seed``) fixes an irregular sea's realisation."""
        sea, heading = self.sea, self.single_heading()
        if sea.spectrum == "regular":
            amplitude = sea.amplitude if sea.amplitude is not None else _given(sea.height) / 2
            omega = sea.omega if sea.omega is not None else 2 * np.pi / _given(sea.period)
            return regular_wave(amplitude, omega, heading, sea.phase or 0.0)
        return irregular_sea(
            sea.spectrum,
            _given(sea.hs),
            _given(sea.tp),
            heading=heading,
            omega_min=_given(sea.omega_min),
            omega_max=_given(sea.omega_max),
            components=_given(sea.components),
            seed=sea.seed if seed is None else seed,
            gamma=3.3 if sea.gamma is None else sea.gamma,
            frequencies=sea.frequencies or "random",
            spreading=sea.spreading,
        )

    def fender_names(self) -> list[str]:
        """The ``[[fender]]`` names, ``"fender K"`` where none is given."""
        return [f.name or f"fender {k + 1}" for k, f in enumerate(self.fenders)]

    def ship_names(self) -> list[str]:
        """The ``[[ship]]`` names, ``"ship K"`` where none is given."""
        return [s.name or f"ship {k + 1}" for k, s in enumerate(self.ships)]

    def impact_names(self) -> list[str]:
        """Each impact's name (``impact K`` where none is given)."""
        return [i.name or f"impact {k + 1}" for k, i in enumerate(self.impacts)]

    def impact_loads(self) -> list[Impact]:
        """The impacts as loads on the modules (module indices)."""
        index = {m.name: k for k, m in enumerate(self.modules)}
        return [
            Impact(
                index[i.module],
                np.array(i.position),
                np.array(i.force),
                i.start,
                i.duration,
                i.shape,
                np.array(i.series) if i.series is not None else np.zeros((0, 2)),
            )
            for i in self.impacts
        ]
