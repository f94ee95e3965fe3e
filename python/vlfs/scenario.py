"""Scenario files (TOML): a structure, a sea, impacts, time and solver settings.

Every table and key is checked; an unknown or malformed key is an
:class:`~vlfs.errors.InputError` naming the file, the table and the key.
See ``examples/paper.toml`` for a complete, commented scenario.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomllib

from .errors import InputError
from .hydro import DOF_NAMES, HydroDB, read_hydro
from .hydro.statespace import DEFAULT_TOLERANCE
from .impacts import SHAPES, Impact
from .sea import FREQUENCY_CHOICES, WaveComponents, irregular_sea, regular_wave
from .structure import Link, Module, Structure

Check = Callable[[str, Any], Any]

#: ``[solver] radiation``: the exact (truncated) convolution or a state-space fit of it.
RADIATION_CHOICES = ("convolution", "state-space")
#: ``[solver] state_space_tolerance`` when none is given (see ``fit_kernel``).
DEFAULT_STATE_SPACE_TOLERANCE = DEFAULT_TOLERANCE


def _number(positive: bool = False, minimum: float | None = None) -> Check:
    def check(where: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise InputError(f"{where} must be a finite number, got {value!r}")
        if positive and not value > 0:
            raise InputError(f"{where} must be > 0, got {value!r}")
        if minimum is not None and value < minimum:
            raise InputError(f"{where} must be >= {minimum}, got {value!r}")
        return float(value)

    return check


def _integer(minimum: int) -> Check:
    def check(where: str, value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise InputError(f"{where} must be an integer >= {minimum}, got {value!r}")
        return value

    return check


def _vector(length: int, nonnegative: bool = False) -> Check:
    def check(where: str, value: Any) -> np.ndarray:
        if (
            not isinstance(value, list)
            or len(value) != length
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        ):
            raise InputError(f"{where} must be a list of {length} numbers, got {value!r}")
        array = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(array)) or (nonnegative and np.any(array < 0)):
            raise InputError(
                f"{where} must be finite{' and >= 0' if nonnegative else ''}, got {value!r}"
            )
        return array

    return check


def _text(choices: tuple[str, ...] | None = None) -> Check:
    def check(where: str, value: Any) -> str:
        if not isinstance(value, str) or (choices is not None and value not in choices):
            expected = f"one of {choices}" if choices else "a string"
            raise InputError(f"{where} must be {expected}, got {value!r}")
        return value

    return check


def _boolean(where: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise InputError(f"{where} must be true or false, got {value!r}")
    return value


def _headings(where: str, value: Any) -> list[float]:
    values = value if isinstance(value, list) else [value]
    if not values:
        raise InputError(f"{where} must be a number or a non-empty list of numbers")
    headings = [_number()(where, v) for v in values]
    if len(set(headings)) != len(headings):
        raise InputError(f"{where} must not repeat a heading, got {value!r}")
    return headings


def _fixed(where: str, value: Any) -> tuple[int, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) and v in DOF_NAMES for v in value):
        raise InputError(f"{where} must be a list of DOF names from {DOF_NAMES}, got {value!r}")
    return tuple(DOF_NAMES.index(v) for v in value)


def _points(where: str, value: Any) -> np.ndarray:
    if not isinstance(value, list) or not value:
        raise InputError(f"{where} must be a list of [x, y, z] points (m), one per body")
    return np.array([_vector(3)(where, point) for point in value])


def _series(where: str, value: Any) -> np.ndarray:
    if not isinstance(value, list) or not all(isinstance(r, list) and len(r) == 2 for r in value):
        raise InputError(f"{where} must be a list of [time (s), factor] pairs, got {value!r}")
    return np.asarray([[_number()(where, a), _number()(where, b)] for a, b in value])


SCHEMA: dict[str, dict[str, tuple[Check, bool]]] = {
    # table -> key -> (check, required)
    "hydro": {
        "file": (_text(), True),
        "interaction": (_boolean, False),
        "gravity_in_stiffness": (_boolean, False),
        "rho": (_number(positive=True), False),
        "g": (_number(positive=True), False),
        "water_depth": (_number(positive=True), False),
        "remove_spikes": (_boolean, False),
        "reference_points": (_points, False),
    },
    "module": {
        "name": (_text(), True),
        "position": (_vector(3), True),
        "mass": (_number(positive=True), True),
        "center_of_gravity": (_vector(3), True),
        "radii_of_gyration": (_vector(3, True), False),
        "inertia": (_vector(3, True), False),
        "body": (_integer(0), False),
        "fixed": (_fixed, False),
    },
    "connector": {
        "name": (_text(), True),
        "between": (lambda w, v: v, True),
        "position": (_vector(3), True),
        "stiffness": (_vector(3, True), True),
        "damping": (_vector(3, True), False),
    },
    "mooring": {
        "name": (_text(), False),
        "module": (_text(), True),
        "position": (_vector(3), True),
        "stiffness": (_vector(3, True), True),
        "damping": (_vector(3, True), False),
    },
    "sea": {
        "spectrum": (_text(("jonswap", "pm", "regular")), True),
        "hs": (_number(positive=True), False),
        "tp": (_number(positive=True), False),
        "gamma": (_number(positive=True), False),
        "heading": (_headings, True),
        "omega_min": (_number(positive=True), False),
        "omega_max": (_number(positive=True), False),
        "components": (_integer(1), False),
        "seed": (_integer(0), False),
        "frequencies": (_text(FREQUENCY_CHOICES), False),
        "spreading": (_number(positive=True), False),
        "amplitude": (_number(positive=True), False),
        "height": (_number(positive=True), False),
        "omega": (_number(positive=True), False),
        "period": (_number(positive=True), False),
        "phase": (_number(), False),
    },
    "impact": {
        "name": (_text(), False),
        "module": (_text(), True),
        "position": (_vector(3), True),
        "force": (_vector(3), True),
        "start": (_number(minimum=0.0), True),
        "duration": (_number(positive=True), True),
        "shape": (_text(SHAPES), False),
        "series": (_series, False),
    },
    "time": {
        "duration": (_number(positive=True), True),
        "dt": (_number(positive=True), True),
        "ramp": (_number(minimum=0.0), False),
    },
    "solver": {
        "scheme": (_text(("newmark", "generalized-alpha", "rk4")), False),
        "beta": (_number(positive=True), False),
        "gamma": (_number(positive=True), False),
        "rho_inf": (_number(minimum=0.0), False),
        "memory": (_number(positive=True), False),
        "fold_memory_tail": (_boolean, False),
        "radiation": (_text(RADIATION_CHOICES), False),
        "state_space_tolerance": (_number(positive=True), False),
        "state_space_passive": (_boolean, False),
    },
}
ARRAYS = ("module", "connector", "mooring", "impact")
_HYDRO_CACHE: dict[tuple[Any, ...], HydroDB] = {}
TABLES = ("hydro", "sea", "time", "solver")


def _check_table(source: str, table: str, raw: Any, index: int | None = None) -> dict[str, Any]:
    label = f"[{table}]" if index is None else f"[[{table}]] #{index + 1}"
    if not isinstance(raw, Mapping):
        raise InputError(f"{source}: {label} must be a table")
    checked = {}
    for key, value in raw.items():
        if key not in SCHEMA[table]:
            raise InputError(
                f"{source}: unknown key {key!r} in {label}; expected one of {sorted(SCHEMA[table])}"
            )
        checked[key] = SCHEMA[table][key][0](f"{source}: {label} {key}", value)
    for key, (_, required) in SCHEMA[table].items():
        if required and key not in checked:
            raise InputError(f"{source}: {label} needs {key!r}")
    return checked


@dataclass
class Scenario:
    """A parsed, validated scenario; ``text`` is the file's text, ``folder`` the
    folder relative paths in it are taken from."""

    text: str
    folder: Path
    source: str
    title: str
    hydro: dict[str, Any]
    modules: list[dict[str, Any]]
    connectors: list[dict[str, Any]]
    moorings: list[dict[str, Any]]
    sea: dict[str, Any]
    impacts: list[dict[str, Any]]
    time: dict[str, Any]
    solver: dict[str, Any]

    @classmethod
    def from_toml(cls, path: str | Path) -> Scenario:
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as err:
            raise InputError(f"{path}: cannot be read: {err}") from None
        return cls.from_text(text, folder=path.parent, source=str(path))

    @classmethod
    def from_text(cls, text: str, folder: str | Path = ".", source: str = "<scenario>") -> Scenario:
        try:
            raw = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise InputError(f"{source}: {err}") from None
        known = {"title", *ARRAYS, *TABLES}
        for key in raw:
            if key not in known:
                raise InputError(
                    f"{source}: unknown top-level key {key!r}; expected {sorted(known)}"
                )
        for table in TABLES[:3]:
            if table not in raw:
                raise InputError(f"{source}: the [{table}] table is missing")
        arrays = {}
        for table in ARRAYS:
            items = raw.get(table, [])
            if not isinstance(items, list):
                raise InputError(f"{source}: {table} must be an array of tables [[{table}]]")
            arrays[table] = [_check_table(source, table, item, k) for k, item in enumerate(items)]
        scenario = cls(
            text=text,
            folder=Path(folder),
            source=source,
            title=str(raw.get("title", "")),
            hydro=_check_table(source, "hydro", raw["hydro"]),
            modules=arrays["module"],
            connectors=arrays["connector"],
            moorings=arrays["mooring"],
            sea=_check_table(source, "sea", raw["sea"]),
            impacts=arrays["impact"],
            time=_check_table(source, "time", raw["time"]),
            solver=_check_table(source, "solver", raw.get("solver", {})),
        )
        scenario._check_references()
        return scenario

    # --- cross-table checks ----------------------------------------------------------

    def _check_references(self) -> None:
        src = self.source
        if not self.modules:
            raise InputError(f"{src}: needs at least one [[module]]")
        names = [m["name"] for m in self.modules]
        if len(set(names)) != len(names):
            raise InputError(f"{src}: module names must be unique, got {names}")
        for k, m in enumerate(self.modules):
            if ("radii_of_gyration" in m) == ("inertia" in m):
                raise InputError(
                    f"{src}: [[module]] #{k + 1} ({m['name']}) needs exactly one of "
                    "'radii_of_gyration' and 'inertia'"
                )
        for k, c in enumerate(self.connectors):
            pair = c["between"]
            where = f"{src}: [[connector]] #{k + 1} ({c['name']}) between"
            if not (
                isinstance(pair, list) and len(pair) == 2 and all(isinstance(p, str) for p in pair)
            ):
                raise InputError(f"{where} must be two module names, got {pair!r}")
            for p in pair:
                if p not in names:
                    raise InputError(f"{where}: unknown module {p!r}; modules are {names}")
            if pair[0] == pair[1]:
                raise InputError(f"{where}: a connector cannot join module {pair[0]!r} to itself")
        for table, items in (("mooring", self.moorings), ("impact", self.impacts)):
            for k, item in enumerate(items):
                if item["module"] not in names:
                    raise InputError(
                        f"{src}: [[{table}]] #{k + 1} module: unknown module "
                        f"{item['module']!r}; modules are {names}"
                    )
        duration = self.time["duration"]
        if self.time["dt"] >= duration:
            raise InputError(
                f"{src}: [time] dt ({self.time['dt']}) must be smaller than duration ({duration})"
            )
        for k, item in enumerate(self.impacts):
            if item["start"] + item["duration"] > duration:
                raise InputError(
                    f"{src}: [[impact]] #{k + 1} start + duration = "
                    f"{item['start'] + item['duration']} s is past the simulated {duration} s"
                )
            if item.get("shape") == "series" and "series" not in item:
                raise InputError(f"{src}: [[impact]] #{k + 1} shape = \"series\" needs 'series'")
        solver, dt = self.solver, self.time["dt"]
        scheme = solver.get("scheme", "newmark")
        if "rho_inf" in solver:
            if scheme != "generalized-alpha":
                raise InputError(f'{src}: [solver] rho_inf applies to scheme = "generalized-alpha"')
            if not 0.0 <= solver["rho_inf"] <= 1.0:
                raise InputError(
                    f"{src}: [solver] rho_inf must be in [0, 1], got {solver['rho_inf']}"
                )
        if scheme != "newmark" and ({"beta", "gamma"} & set(solver)):
            raise InputError(
                f'{src}: [solver] beta and gamma apply to scheme = "newmark" (not to "{scheme}")'
            )
        if solver.get("gamma", 0.5) < 0.5:
            raise InputError(f"{src}: [solver] gamma must be >= 0.5, got {solver['gamma']}")
        if solver.get("memory", 60.0) < dt:
            raise InputError(
                f"{src}: [solver] memory ({solver['memory']} s) must be at least [time] dt ({dt} s)"
            )
        for key in ("state_space_tolerance", "state_space_passive"):
            if key in solver and solver.get("radiation", "convolution") != "state-space":
                raise InputError(f'{src}: [solver] {key} applies to radiation = "state-space"')
        if "state_space_tolerance" in solver:
            if not solver["state_space_tolerance"] < 1.0:
                raise InputError(
                    f"{src}: [solver] state_space_tolerance must be < 1 (a relative error), "
                    f"got {solver['state_space_tolerance']}"
                )
        sea = self.sea
        if sea["spectrum"] == "regular":
            if ("amplitude" in sea) == ("height" in sea) or ("omega" in sea) == ("period" in sea):
                raise InputError(
                    f"{src}: [sea] regular waves need one of amplitude/height "
                    "and one of omega/period"
                )
        else:
            for key in ("hs", "tp", "omega_min", "omega_max", "components"):
                if key not in sea:
                    raise InputError(f"{src}: [sea] {sea['spectrum']} needs {key!r}")
            if sea["omega_max"] <= sea["omega_min"]:
                raise InputError(f"{src}: [sea] omega_max must exceed omega_min")

    # --- variants ------------------------------------------------------------------------

    @property
    def headings(self) -> list[float]:
        """Wave headings (deg) the scenario asks for."""
        return list(self.sea["heading"])

    def with_heading(self, heading: float) -> Scenario:
        """A copy with the single wave heading ``heading`` (deg)."""
        other = copy.deepcopy(self)
        other.sea["heading"] = [float(heading)]
        return other

    def without_impacts(self) -> Scenario:
        """A copy with no impacts."""
        other = copy.deepcopy(self)
        other.impacts = []
        return other

    def single_heading(self) -> float:
        if len(self.headings) != 1:
            raise InputError(
                f"{self.source}: [sea] heading lists {self.headings}; pick one with "
                "Scenario.with_heading(deg)"
            )
        return self.headings[0]

    # --- building the model --------------------------------------------------------------

    def load_hydro(self) -> HydroDB:
        """The ``[hydro]`` database (read once per file, options and modification time)."""
        file = self.hydro["file"]
        path: str | Path = file if file.startswith("builtin:") else self.folder / file
        options = tuple(
            sorted(
                (k, self.hydro[k] if k != "reference_points" else tuple(map(tuple, self.hydro[k])))
                for k in ("rho", "g", "water_depth", "reference_points")
                if k in self.hydro
            )
        )
        stamp = Path(path).stat().st_mtime_ns if Path(path).exists() else 0
        key = (str(path), options, stamp)
        if key not in _HYDRO_CACHE:
            _HYDRO_CACHE.clear()  # one database at a time: they can be large
            _HYDRO_CACHE[key] = read_hydro(path, **dict(options))
        return _HYDRO_CACHE[key]

    def structure(self, hydro: HydroDB | None = None) -> Structure:
        """The RMFC model on the ``[hydro]`` database; every ``[sea] heading``
        (and every spread direction's mean) must lie within the database's headings."""
        hydro = self.load_hydro() if hydro is None else hydro
        for heading in self.headings:
            try:
                hydro.heading_weights(heading)
            except InputError as err:
                raise InputError(f"{self.source}: [sea] heading: {err}") from None
        index = {m["name"]: k for k, m in enumerate(self.modules)}
        modules = []
        for m in self.modules:
            if "inertia" in m:
                inertia = np.diag(m["inertia"])
            else:
                inertia = m["mass"] * np.diag(m["radii_of_gyration"] ** 2)
            modules.append(
                Module(
                    m["name"],
                    m["position"],
                    m["mass"],
                    m["center_of_gravity"],
                    inertia,
                    m.get("body", 0),
                    m.get("fixed", ()),
                )
            )
        connectors = [
            Link(
                c["name"],
                (index[c["between"][0]], index[c["between"][1]]),
                c["position"],
                c["stiffness"],
                c.get("damping", np.zeros(3)),
            )
            for c in self.connectors
        ]
        moorings = [
            Link(
                m.get("name", f"mooring {k + 1}"),
                (index[m["module"]],),
                m["position"],
                m["stiffness"],
                m.get("damping", np.zeros(3)),
            )
            for k, m in enumerate(self.moorings)
        ]
        return Structure(
            hydro,
            modules,
            connectors,
            moorings,
            interaction=self.hydro.get("interaction", False),
            gravity_in_stiffness=self.hydro.get("gravity_in_stiffness"),
            remove_spikes=self.hydro.get("remove_spikes", False),
            fold_memory_tail=self.solver.get("fold_memory_tail", True),
        )

    def waves(self, seed: int | np.random.SeedSequence | None = None) -> WaveComponents:
        """The sea's components for the scenario's single heading; ``seed``
        (default: ``[sea] seed``) fixes an irregular sea's realisation."""
        sea, heading = self.sea, self.single_heading()
        if sea["spectrum"] == "regular":
            amplitude = sea.get("amplitude", sea.get("height", 0.0) / 2)
            omega = sea.get("omega", 2 * np.pi / sea.get("period", 1.0))
            return regular_wave(amplitude, omega, heading, sea.get("phase", 0.0))
        return irregular_sea(
            sea["spectrum"],
            sea["hs"],
            sea["tp"],
            heading=heading,
            omega_min=sea["omega_min"],
            omega_max=sea["omega_max"],
            components=sea["components"],
            seed=sea.get("seed", 0) if seed is None else seed,
            gamma=sea.get("gamma", 3.3),
            frequencies=sea.get("frequencies", "random"),
            spreading=sea.get("spreading"),
        )

    def impact_loads(self) -> list[Impact]:
        index = {m["name"]: k for k, m in enumerate(self.modules)}
        return [
            Impact(
                index[i["module"]],
                i["position"],
                i["force"],
                i["start"],
                i["duration"],
                i.get("shape", "rectangular"),
                i.get("series", np.zeros((0, 2))),
            )
            for i in self.impacts
        ]
