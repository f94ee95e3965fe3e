"""Long-term statistics of the connector loads over a site's scatter diagram.

Every cell ``c`` of the site (:mod:`vlfs.site`: ``hs``, ``tp``, heading and
probability ``p_c``) is the scenario's sea in that sea state, and the linear
model's spectral statistics there (:class:`vlfs.spectral.SpectralModel`, one
transfer-function solve per heading for all its cells) give each load's
moments ``m0, m1, m2, m4``.

Extremes. A cell's load maxima come at the rate ``nu_c`` and exceed ``x``
with the short-term probability ``Q_c(x)``: one maximum per zero up-crossing,
``nu_c = sqrt(m2 / m0) / (2 pi)``, Rayleigh ``Q_c = exp(-x^2 / (2 m0))``
(``law="rayleigh"``, the narrow-band linear response), or every peak,
``nu_c = sqrt(m4 / m2) / (2 pi)`` with Rice's distribution of bandwidth
``eps`` (``law="rice"``). An individual maximum of the long term exceeds ``x``
with ``Q(x) = sum_c p_c nu_c Q_c(x) / sum_c p_c nu_c`` (DNV-RP-C205, Naess and
Moan 2013), and ``N`` years hold ``n_N = N T_year sum_c p_c nu_c`` maxima
(``T_year`` = 365.25 days). The ``N``-year load ``x_N`` is the level that
``n_N`` maxima exceed once on average: ``n_N Q(x_N) = 1``. With the maxima
independent, the largest load in ``N`` years stays below ``x`` with the
probability ``exp(-n_N Q(x))``: ``x_N`` is its ``1/e`` quantile, and its 5%
and 95% quantiles bound where the largest load of ``N`` years falls with 90%
probability. The spectral model is exact for the linear model, so that
interval is the scatter of the largest load itself, not an uncertainty of the
estimate. Each cell contributes ``p_c nu_c Q_c(x_N) / sum_c p_c nu_c Q_c(x_N)``
of the exceedances of ``x_N``.

Fatigue. With a detail's stress per unit load ``k`` (Pa/N, per direction)
the stress spectrum's moments are ``k^2 m_i``, and the cell's damage in a year
``D_c`` is :func:`vlfs.fatigue.spectral_damage` (Dirlik or narrow band) on an
S-N curve in MPa; the annual damage is ``D = sum_c p_c D_c``, the fatigue life
``1 / D`` years, and a cell contributes ``p_c D_c / D``.

Time domain. Where the sea states' model is not linear (force-displacement
laws, fenders, links that can break or be released: ``method="auto"`` then
chooses it), or when asked (``method="time-domain"``), each cell runs a
campaign of its own (:func:`vlfs.montecarlo`, ``seeds`` seeds, default 20, of
``duration`` s, default the ramp and 3 hours, the short-term sea state of
DNV-RP-C205) in that sea state's waves alone (impacts and ships are accidental
cases, not sea states). Each load's record maximum in cell ``c`` follows the
Gumbel law ``F_c(x) = exp(-exp(-(x - mu_c) / beta_c))`` fitted by maximum
likelihood to the seeds' maxima (DNV-RP-C205, short-term extremes from
simulated records; Naess and Moan 2013): the law the largest of many nearly
independent peaks tends to, and one that extrapolates, where the empirical
distribution of 20 maxima says nothing beyond the largest of them, which is
where the N-year load of the cells that matter lies. The long-term record
maximum then stays below ``x`` with the probability ``prod_c F_c(x)^(p_c)`` (the
"all sea states" approach), and ``N`` years hold ``n_N = N T_year / T`` records
of length ``T``: the largest load of ``N`` years stays below ``x`` with the
probability ``exp(n_N sum_c p_c ln F_c(x))``. The ``N``-year load ``x_N`` is, as
in the spectral case, where ``n_N sum_c p_c (-ln F_c(x_N)) = 1`` (its ``1/e``
quantile: for the linear model ``-ln F_c = nu_c T Q_c`` and the two agree), and
its quantiles follow from the same law. Unlike the spectral results these carry
the sampling error of the seeds: ``long_term_load_standard_error`` is that of
``x_N`` from the Gumbel fits' asymptotic covariance by the delta method
(:func:`vlfs.longterm_time.level_standard_error`); the per-seed maxima are given
with them. The record minima give the
other way's long-term load, ``long_term_minimum`` (the level the load falls
below once on average in ``N`` years: a compression for a load positive in
tension), by the same Gumbel fits to the minima's negatives, where a nonlinear
link's two ways differ. A cell's fatigue is its seeds' rainflow damage
(:mod:`vlfs.campaign.fatigue`): their mean per record times the records in a
year, ``D_c``, with its standard error ``SE_c``; ``D = sum_c p_c D_c``, its
standard error ``sqrt(sum_c p_c^2 SE_c^2)``. Every cell has the same record
length; its seeds are its own (:func:`vlfs.longterm_time.cell_seed`), drawn
from the scenario's seed and the cell's sea state, so that cells are
independent and a cell has the same seeds in any site.

The cells run on threads or on a Dask client's workers; with ``store`` (a
folder, :class:`CellStore`) each finished cell is kept there, named by a digest
of everything that makes it (the scenario, the cell, the fatigue detail, the
vlfs version) and with the SHA-256 of its results, so a run started again takes
the finished cells whose results match their checksum and computes the rest (a
cell file that does not is reported by name and computed again). A run holds
the store's lock: a second run on the same store waits for it, then takes its
cells.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from scipy.special import ndtr

from .atomic import write_netcdf
from .campaign.plan import fingerprint
from .campaign.store import LockedStore, contents_checksum
from .errors import InputError
from .fatigue import (
    PASCAL_PER_MPA,
    YEAR,
    FatigueDetail,
    detail_attributes,
    fatigue_results,
    spectral_damage,
    spectral_range_moment,
)
from .frequency import RADIATIONS
from .longterm_time import CELL_DIMENSIONS as TIME_CELL_DIMENSIONS
from .longterm_time import (
    check_time_domain,
    nonlinear_places,
    time_domain_cell,
    time_domain_dataset,
)
from .scenario import Scenario
from .simulate import labels
from .site import SeaStates, SiteTable, sea_states
from .spectral import IrregularSea, SpectralModel

#: Return periods (years) of the loads given when none are asked for.
YEARS = (1.0, 10.0, 100.0)
#: Quantiles of the largest load in a return period.
QUANTILES = (0.05, 0.5, 0.95)
#: Levels of the long-term exceedance curve, from 0 to 1.2 times the longest
#: return period's load.
LEVELS = 200
LAWS = ("rayleigh", "rice")

__all__ = ["YEAR", "CellStore", "FatigueDetail", "cell_statistics", "longterm"]

#: How the cells are computed: chosen from the model, spectral, or by time-domain campaigns.
METHODS = ("auto", "spectral", "time-domain")


def cell_statistics(
    model: SpectralModel, hs: float, tp: float, fatigue: FatigueDetail | None
) -> dict[str, np.ndarray]:
    """One cell's results: the connector loads' ``moments`` (4, C, 3) in the sea
    state ``hs`` (m), ``tp`` (s), the share of its variance in the sea's frequency
    range (``share_in_range``) and, with ``fatigue``, the ``damage`` (C, 3) of a
    year in it and the loads' ``range_moment`` (C, 3): ``sum n S^m`` of their ranges
    (N) in a year, ``m`` the detail's :attr:`~vlfs.fatigue.FatigueDetail.slope`."""
    stats = model.statistics(YEAR, hs=hs, tp=tp)
    moments = stats.connector_force_moments.values
    values = {
        "moments": moments,
        "share_in_range": np.array(stats.attrs["sea_variance_share_in_range"]),
    }
    if fatigue is not None:
        factors = fatigue.factors(model.labels["connector"]) / PASCAL_PER_MPA  # MPa per N
        damage, range_moment = np.zeros(moments.shape[1:]), np.zeros(moments.shape[1:])
        for c, d in np.ndindex(*damage.shape):
            m0, m1, m2, m4 = (float(m) for m in moments[:, c, d])
            k2 = factors[c, d] ** 2
            stress = (m0 * k2, m1 * k2, m2 * k2, m4 * k2)
            damage[c, d] = spectral_damage(
                stress, YEAR, fatigue.curve, method=fatigue.method, thickness=fatigue.thickness
            )
            range_moment[c, d] = spectral_range_moment(
                (m0, m1, m2, m4), YEAR, fatigue.slope, fatigue.method
            )
        values["damage"] = damage
        values["range_moment"] = range_moment
    return values


def cell_key(fatigue: FatigueDetail | None, connectors: list[str]) -> tuple[Any, ...] | None:
    """What of a fatigue detail makes a cell's results: the curve, the stress per
    load of each connector (Pa/N), the method, the thickness and the slope of the
    damage-equivalent load (not its cycles or the design life, which are the
    assembly's)."""
    if fatigue is None:
        return None
    factors = fatigue.factors(connectors)
    return (fatigue.curve, factors, fatigue.method, fatigue.thickness, fatigue.slope)


def longterm(
    scenario: Scenario,
    site: SiteTable | None = None,
    *,
    years: Sequence[float] = YEARS,
    law: str | None = None,
    fatigue: FatigueDetail | None = None,
    threads: int | None = None,
    client: Any = None,
    store: str | Path | None = None,
    radiation: str = "database",
    progress: Callable[[int], object] | None = None,
    method: str = "auto",
    seeds: int | None = None,
    duration: float | None = None,
    hysteresis: float = 0.0,
) -> xr.Dataset:
    """Long-term extremes and fatigue of the connector loads over a scatter diagram.

    Parameters
    ----------
    scenario : Scenario
        An irregular sea (its spectrum, ``gamma``, frequencies and spreading are
        every cell's); its heading is that of cells that give none.
    site : SiteTable, optional
        The scatter diagram (:func:`vlfs.site.read_site`); the scenario's
        ``[site]`` by default.
    years : sequence of float
        Return periods (years, > 0) of the loads.
    law : {"rayleigh", "rice"}, optional
        Short-term law of the maxima of spectral cells: one a zero up-crossing,
        Rayleigh (the default); or every peak, Rice's law of the response's
        bandwidth. The time domain fits a Gumbel law to the record maxima
        instead, and refuses a ``law``.
    fatigue : FatigueDetail, optional
        The S-N curve and stress per load of the fatigue; the scenario's
        ``[fatigue]`` table by default (no fatigue without either).
    threads : int, optional
        Cells computed at once on this machine (default: its cores).
    client : dask.distributed.Client, optional
        Compute the cells on this client's workers instead.
    store : path, optional
        Folder where each finished cell is kept, and taken from on a new run
        (:class:`CellStore`); locked while the run uses it.
    radiation : {"database", "kernel"}
        As in :func:`vlfs.spectral.spectral`, for spectral cells (time-domain cells
        take the scenario's ``[solver] radiation``, and refuse ``"kernel"``).
    progress : callable, optional
        Called with the number of cells each time some are done.
    method : {"auto", "spectral", "time-domain"}
        Spectral statistics of the linear model, or a campaign per cell (see the
        module's "Time domain"); "auto" runs the time domain where the sea states'
        model is not linear (laws, fenders, links that break or are released) and
        the spectral model elsewhere.
    seeds : int, optional
        Seeds of each time-domain cell (>= 5; default 20).
    duration : float, optional
        Record length of each time-domain seed (s), the ramp included (default:
        the scenario's ramp plus 3 hours).
    hysteresis : float
        The reversals' hysteresis (N) of the time-domain fatigue (0: lossless;
        :func:`vlfs.montecarlo`).

    Returns
    -------
    xarray.Dataset
        Per cell (``hs`` m, ``tp`` s, ``heading`` deg, ``probability``, and the
        ``period`` the site gave): ``connector_force_std`` (N),
        ``connector_force_zero_upcrossing_period`` (s), ``connector_force_moments``
        (N^2 (rad/s)^k) and ``sea_variance_share_in_range``; per
        connector and direction: ``maxima_per_year``, ``long_term_load``
        (years; N), ``long_term_load_quantile`` (years, quantile; N: of the
        largest load in the return period), the exceedance curve
        ``exceedance_probability`` at ``exceedance_level`` (level; N) and the
        cells' ``exceedance_contribution`` (years, cell); with ``fatigue``,
        ``cell_damage`` (of a year in the cell), ``damage_contribution`` (cell),
        ``stress_per_load`` (Pa/N) and those of
        :func:`vlfs.fatigue.fatigue_results`: ``annual_damage`` (1/year),
        ``fatigue_life`` (years), ``design_damage`` and
        ``damage_equivalent_load`` (N), of the design life.

        In the time domain (attribute ``method``): per cell and seed
        ``record_maximum`` and ``record_std`` (N) and, with fatigue, ``record_damage``; per cell
        ``connector_force_std`` (the root of the seeds' mean variance, N),
        ``gumbel_location`` and ``gumbel_scale`` (N), ``cell_damage`` (1/year) and
        its ``cell_damage_standard_error``; ``records_per_year``; ``long_term_load``
        and its ``long_term_load_standard_error`` (N), the other way
        ``record_minimum`` (per seed), ``long_term_minimum`` and its
        ``long_term_minimum_standard_error`` (N),
        ``long_term_load_quantile``, ``exceedance_probability`` (of a record's
        maximum) at ``exceedance_level``, ``exceedance_contribution``, the fatigue
        results as above and ``annual_damage_standard_error``.

    Raises
    ------
    InputError
        No site, a regular sea, a return period that is not > 0, an unknown
        ``law`` or one given to time-domain cells, a heading outside the
        database's, a fatigue detail without factors for every connector, or a
        ``store`` that is a file or holds something other than a regular file
        where a cell's file goes; an unknown
        ``method``; ``method="spectral"`` of a model that is not linear (naming
        where, and saying to use the time domain); bad ``seeds`` or ``duration``; a
        ``hysteresis`` other than 0 without fatigue or with spectral cells; an
        unknown ``radiation``, or ``"kernel"`` given to time-domain cells.
    """
    if site is None:
        site = scenario.site
    if site is None:
        raise InputError(f"{scenario.source}: has no [site] table; give a site (a scatter diagram)")
    spans = np.asarray(years, dtype=float)
    if spans.ndim != 1 or spans.size == 0 or not np.all(np.isfinite(spans) & (spans > 0)):
        raise InputError(f"years must be return periods > 0, got {list(years)!r}")
    if law is not None and law not in LAWS:
        raise InputError(f"law must be one of {LAWS}, got {law!r}")
    if fatigue is None and scenario.fatigue is not None:
        fatigue = FatigueDetail.from_table(scenario.fatigue)
    if fatigue is not None:
        fatigue.factors([c.name for c in scenario.connectors])  # refused before any work
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    places = nonlinear_places(scenario)
    if method == "auto":
        method = "time-domain" if places else "spectral"
    if method == "spectral" and places:
        raise InputError(
            f"{places[0]}: the spectral long term solves the linear model, and "
            f"{len(places)} place(s) make the sea states' model nonlinear (laws, fenders, "
            "links that break or are released); use the time domain: "
            'method="time-domain" (vlfs longterm --analysis time-domain)'
        )
    if method == "time-domain" and law is not None:
        raise InputError(
            f"law = {law!r} is the short-term law of spectral cells; the time domain "
            "fits a Gumbel law to each cell's record maxima (leave the law out)"
        )
    if radiation not in RADIATIONS:
        raise InputError(f"radiation must be one of {RADIATIONS}, got {radiation!r}")
    if method == "time-domain" and radiation != "database":
        raise InputError(
            f"radiation = {radiation!r} is the radiation of spectral cells; time-domain "
            "cells take the scenario's [solver] radiation (leave radiation out)"
        )
    if hysteresis != 0.0 and (fatigue is None or method == "spectral"):
        raise InputError(
            f"hysteresis = {hysteresis!r} filters the time-domain fatigue's reversals; "
            f"this run has {'no fatigue' if fatigue is None else 'spectral cells'}"
        )
    timed = check_time_domain(scenario, seeds, duration) if method == "time-domain" else None
    sea = IrregularSea.of(scenario)
    states = sea_states(
        site,
        heading=scenario.headings[0] if len(scenario.headings) == 1 else None,
        spectrum=sea.spectrum,
        gamma=sea.gamma,
    )
    with CellStore(store) as stored:
        cells = run_cells(
            scenario,
            states,
            fatigue,
            radiation,
            threads=threads,
            client=client,
            store=stored,
            progress=progress,
            timed=None if timed is None else (*timed, hysteresis),
        )
    if timed is not None:
        data = time_domain_dataset(
            scenario, states, cells, spans, np.asarray(QUANTILES), LEVELS, fatigue, *timed
        )
        data.attrs["cells_from_store"] = stored.reused
        return data
    data = longterm_dataset(scenario, states, cells, spans, law or "rayleigh", fatigue)
    data.attrs["cells_from_store"] = stored.reused
    return data


def run_cells(
    scenario: Scenario,
    states: SeaStates,
    fatigue: FatigueDetail | None,
    radiation: str,
    *,
    threads: int | None,
    client: Any,
    store: CellStore,
    progress: Callable[[int], object] | None,
    timed: tuple[int, float, float] | None = None,
) -> list[dict[str, np.ndarray]]:
    """Every cell's :func:`cell_statistics`, or with ``timed`` (seeds, duration,
    hysteresis) its :func:`~vlfs.longterm_time.time_domain_cell`, from ``store``
    where it has them (and they are sound), else computed and stored."""
    from . import __version__

    results: list[dict[str, np.ndarray] | None] = [None] * states.hs.size
    todo: dict[float, list[tuple[int, str]]] = {}
    stamp = hydro_stamp(scenario) if store.folder is not None else 0
    detail = cell_key(fatigue, [c.name for c in scenario.connectors])
    for k in range(states.hs.size):
        heading = float(states.heading[k])
        key = ""
        if store.folder is not None:
            cell = scenario.with_heading(heading).to_mapping()
            for table in ("site", "fatigue"):  # the cell's fatigue detail is in the key
                cell.pop(table, None)
            for name in ("hs", "tp"):  # the cell's own are in the key
                cell["sea"].pop(name)
            parts: tuple[Any, ...] = (
                cell,
                float(states.hs[k]),
                float(states.tp[k]),
                radiation,
                detail,
                stamp,
            )
            if timed is not None:
                parts = (*parts, "time-domain", *timed)
            key = fingerprint(*parts, previous=__version__)
            results[k] = store.read(key)
            if results[k] is not None:
                store.reused += 1
                if progress is not None:
                    progress(1)
                continue
        todo.setdefault(heading, []).append((k, key))

    def finish(k: int, key: str, values: dict[str, np.ndarray]) -> None:
        results[k] = values
        store.write(key, values)
        if progress is not None:
            progress(1)

    if timed is not None:
        run_time_cells(scenario, states, fatigue, timed, todo, threads, client, finish)
        assert all(r is not None for r in results)
        return results  # type: ignore[return-value]
    for heading, pending in todo.items():
        model = SpectralModel.of(scenario.with_heading(heading), radiation=radiation)
        arguments = [(float(states.hs[k]), float(states.tp[k])) for k, _ in pending]
        if client is not None:
            from dask.distributed import as_completed

            shared = client.scatter(model, broadcast=True)
            futures = {
                client.submit(cell_statistics, shared, hs, tp, fatigue, pure=False): job
                for job, (hs, tp) in zip(pending, arguments, strict=True)
            }
            for future in as_completed(futures):
                finish(*futures[future], future.result())
            continue
        workers = (os.cpu_count() or 1) if threads is None else max(1, int(threads))
        with ThreadPoolExecutor(workers) as pool:
            done = pool.map(
                lambda a, model=model: cell_statistics(model, a[0], a[1], fatigue), arguments
            )
            for (k, key), values in zip(pending, done, strict=True):
                finish(k, key, values)
    assert all(r is not None for r in results)
    return results  # type: ignore[return-value]


def run_time_cells(
    scenario: Scenario,
    states: SeaStates,
    fatigue: FatigueDetail | None,
    timed: tuple[int, float, float],
    todo: dict[float, list[tuple[int, str]]],
    threads: int | None,
    client: Any,
    finish: Callable[[int, str, dict[str, np.ndarray]], None],
) -> None:
    """The time-domain cells of ``todo`` (by heading: cell and key): one after the
    other here, each campaign on ``threads`` Rust threads, or with ``client`` each
    campaign planned here and its chunks run on the workers (one thread each), up
    to 8 cells at once; ``finish`` takes each cell's results."""
    seeds, duration, hysteresis = timed
    jobs = [
        (k, key, float(states.hs[k]), float(states.tp[k]), heading)
        for heading, pending in todo.items()
        for k, key in pending
    ]
    options: dict[str, Any] = dict(
        seeds=seeds, duration=duration, fatigue=fatigue, hysteresis=hysteresis
    )
    if client is None:
        for k, key, hs, tp, heading in jobs:
            values = time_domain_cell(
                scenario, hs, tp, heading, threads=threads, client=None, **options
            )
            finish(k, key, values)
        return

    def cell(job: tuple[int, str, float, float, float]) -> dict[str, np.ndarray]:
        _, _, hs, tp, heading = job
        return time_domain_cell(scenario, hs, tp, heading, threads=1, client=client, **options)

    # Each cell's plan here (its model and waves, bitwise those of a run on this
    # machine), its chunks on the workers; cells at once, so the workers have work.
    with ThreadPoolExecutor(max(1, min(len(jobs), 8))) as pool:
        for job, values in zip(jobs, pool.map(cell, jobs), strict=True):
            finish(job[0], job[1], values)


def hydro_stamp(scenario: Scenario) -> int:
    """The modification time (ns) of the scenario's database file (0 for a builtin)."""
    path = Path(scenario.hydro_path())
    return path.stat().st_mtime_ns if path.exists() else 0


#: The format of a cell file (changed whenever its contents change meaning).
CELL_FORMAT = "vlfs-longterm-cell-1"
#: Dimensions of a cell's results in its file (others are scalars).
CELL_DIMENSIONS = {
    "moments": ("moment", "connector", "direction"),
    "damage": ("connector", "direction"),
    "range_moment": ("connector", "direction"),
    **TIME_CELL_DIMENSIONS,
}


class CellStore(LockedStore):
    """The folder of a long-term run's finished cells (:class:`LockedStore`), or none.

    A cell's file, ``cell-<digest>.nc``, is named by the fingerprint of all that
    makes the cell and holds that fingerprint and the SHA-256 of its results
    (:func:`vlfs.campaign.store.contents_checksum`). A file that cannot be read,
    belongs to other work or whose results do not match their checksum is reported
    by name and its cell computed again (and stored anew): it is never taken."""

    WORK = "long-term run"
    ITEMS = "cells"

    def __init__(self, folder: str | Path | None) -> None:
        super().__init__(folder)
        #: Cells taken from the store by this run.
        self.reused = 0

    def path(self, key: str) -> Path:
        """Where the file of the cell of fingerprint ``key`` is (or would be)."""
        assert self.folder is not None
        return self.folder / f"cell-{key[:32]}.nc"

    def read(self, key: str) -> dict[str, np.ndarray] | None:
        """The stored results of the cell of fingerprint ``key``, or ``None`` when
        there are none or they are unsound (then with a warning naming the file).

        Raises
        ------
        InputError
            The cell's path is not a regular file (a folder, a device): a store
            replaces nothing else.
        """
        if self.folder is None:
            return None
        path = self.path(key)
        if not path.exists() and not path.is_symlink():
            return None
        if not path.is_file():
            raise InputError(
                f"{path}: is not a regular file, so not a cell of this store; remove it or "
                "use another store"
            )
        try:
            with xr.open_dataset(path, engine="h5netcdf") as opened:
                data = opened.load()
        except Exception as err:  # any failure to read is a corrupt cell
            return self._unsound(path, f"cannot be read ({err})")
        if data.attrs.get("format") != CELL_FORMAT:
            return self._unsound(path, f"is in the format {data.attrs.get('format')!r}")
        if data.attrs.get("fingerprint") != key:
            return self._unsound(path, "belongs to another cell (its fingerprint differs)")
        values = {name: data[name].values for name in data.data_vars}
        if contents_checksum(values) != data.attrs.get("contents_sha256"):
            return self._unsound(
                path,
                "its results do not match the checksum they were stored with (the file "
                "was changed or damaged)",
            )
        return values

    @staticmethod
    def _unsound(path: Path, why: str) -> None:
        warnings.warn(f"corrupt cell {path}: {why}; computing the cell again", stacklevel=4)
        return None

    def write(self, key: str, values: dict[str, np.ndarray]) -> None:
        """Stores a cell's results (atomically), when there is a store."""
        if self.folder is None:
            return
        data = xr.Dataset(
            {
                name: (CELL_DIMENSIONS.get(name, ()), np.asarray(value))
                for name, value in values.items()
            },
            attrs={
                "format": CELL_FORMAT,
                "fingerprint": key,
                "contents_sha256": contents_checksum(values),
            },
        )
        write_netcdf(data, self.path(key))


def exceedance_rates(
    moments: np.ndarray, levels: np.ndarray, law: str
) -> tuple[np.ndarray, np.ndarray]:
    """Each cell's rate of maxima ``nu_c`` (cells, ...) in 1/s and its rate of maxima
    above ``levels`` (cells, m, ...) by ``law``, for the moments (cells, 4, ...)."""
    m0, _, m2, m4 = np.moveaxis(moments, 1, 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        crossings = np.where(m0 > 0, np.sqrt(m2 / m0) / (2 * np.pi), 0.0)
        eta = levels / np.sqrt(np.where(m0 > 0, m0, 1.0))[:, None]
        if law == "rayleigh":
            tail = np.exp(-0.5 * eta**2)
            rate = crossings
        else:  # Rice's law of all peaks, of bandwidth eps
            rate = np.where(m2 > 0, np.sqrt(m4 / np.where(m2 > 0, m2, 1.0)) / (2 * np.pi), 0.0)
            root = np.clip(m2 / np.sqrt(np.where(m0 * m4 > 0, m0 * m4, 1.0)), 0.0, 1.0)
            eps = np.maximum(np.sqrt(1 - root**2), 1e-12)[:, None]
            tail = (
                1
                - ndtr(eta / eps)
                + root[:, None] * np.exp(-0.5 * eta**2) * ndtr(eta * root[:, None] / eps)
            )
    above = np.where((m0 > 0)[:, None], rate[:, None] * tail, 0.0)
    return rate, above


def levels_at_rates(
    moments: np.ndarray, weights: np.ndarray, targets: np.ndarray, law: str
) -> np.ndarray:
    """The levels (targets, ...) whose long-term rate of maxima above them,
    ``sum_c p_c nu_c Q_c(x)`` with ``weights`` p_c, is each of ``targets`` (1/s):
    bisection on the decreasing rate."""
    sigma = np.sqrt(np.max(moments[:, 0], axis=0))
    low = np.zeros((targets.size, *sigma.shape))
    high = np.broadcast_to(40.0 * sigma, low.shape).copy()
    for _ in range(100):
        middle = 0.5 * (low + high)
        _, above = exceedance_rates(moments, middle, law)
        rate = np.tensordot(weights, above, axes=1)
        over = rate > targets.reshape(-1, *([1] * sigma.ndim))
        low, high = np.where(over, middle, low), np.where(over, high, middle)
    return 0.5 * (low + high)


def longterm_dataset(
    scenario: Scenario,
    states: SeaStates,
    cells: list[dict[str, np.ndarray]],
    years: np.ndarray,
    law: str,
    fatigue: FatigueDetail | None,
) -> xr.Dataset:
    """The results of :func:`longterm` from every cell's :func:`cell_statistics`."""
    moments = np.stack([c["moments"] for c in cells])  # (cell, 4, C, 3)
    p = states.probability
    rate, _ = exceedance_rates(moments, np.zeros((1, *moments.shape[2:])), law)
    per_year = YEAR * np.tensordot(p, rate, axes=1)  # maxima a year
    quantiles = np.asarray(QUANTILES)
    # N-year load: rate 1 / (N year); quantile q of the N-year maximum: -ln q / (N year)
    targets = np.concatenate([1.0 / years, np.outer(-np.log(quantiles), 1.0 / years).ravel()])
    levels = levels_at_rates(moments, p, targets / YEAR, law)
    load, spread = levels[: years.size], levels[years.size :]
    spread = np.moveaxis(spread.reshape(quantiles.size, years.size, *load.shape[1:]), 0, 1)
    _, at_load = exceedance_rates(moments, load, law)  # (cell, years, C, 3)
    weighted = p[:, None, None, None] * at_load
    with np.errstate(invalid="ignore", divide="ignore"):
        contribution = np.nan_to_num(weighted / weighted.sum(axis=0))
    grid = np.linspace(0.0, 1.2, LEVELS)[:, None, None] * load[-1]
    _, above = exceedance_rates(moments, grid, law)
    with np.errstate(invalid="ignore", divide="ignore"):
        exceedance = np.nan_to_num(YEAR * np.tensordot(p, above, axes=1) / per_year)
    m0, _, m2, _ = np.moveaxis(moments, 1, 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        period = np.where(m2 > 0, 2 * np.pi * np.sqrt(m0 / np.where(m2 > 0, m2, 1.0)), np.inf)
    structure_labels = labels(scenario.structure())
    loads = ("connector", "direction")
    variables: dict[str, tuple[tuple[str, ...], np.ndarray, dict[str, str]]] = {
        "connector_force_std": (("cell", *loads), np.sqrt(m0), {"units": "N"}),
        "connector_force_zero_upcrossing_period": (("cell", *loads), period, {"units": "s"}),
        "connector_force_moments": (
            ("cell", "moment", *loads),
            moments,
            {"units": "N^2 (rad/s)^k"},
        ),
        "sea_variance_share_in_range": (
            ("cell",),
            np.array([float(c["share_in_range"]) for c in cells]),
            {"units": "1"},
        ),
        "maxima_per_year": (loads, per_year, {"units": "1/year"}),
        "long_term_load": (
            ("years", *loads),
            load,
            {"units": "N", "definition": "exceeded once on average in the return period"},
        ),
        "long_term_load_quantile": (
            ("years", "quantile", *loads),
            spread,
            {"units": "N", "definition": "quantile of the largest load in the return period"},
        ),
        "exceedance_level": (("level", *loads), grid, {"units": "N"}),
        "exceedance_probability": (
            ("level", *loads),
            exceedance,
            {"units": "1", "definition": "probability that a maximum exceeds the level"},
        ),
        "exceedance_contribution": (
            ("years", "cell", *loads),
            np.moveaxis(contribution, 0, 1),
            {"units": "1", "definition": "share of the exceedances of long_term_load"},
        ),
    }
    if fatigue is not None:
        damage = np.stack([c["damage"] for c in cells])
        annual = np.tensordot(p, damage, axes=1)
        range_moment = np.tensordot(p, np.stack([c["range_moment"] for c in cells]), axes=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.nan_to_num(p[:, None, None] * damage / annual)
        factors = fatigue.factors(structure_labels["connector"])
        variables |= {
            "cell_damage": (("cell", *loads), damage, {"units": "1/year"}),
            **fatigue_results(annual, range_moment, fatigue, loads),
            "damage_contribution": (("cell", *loads), share, {"units": "1"}),
            "stress_per_load": (loads, factors, {"units": "Pa/N"}),
        }
    data = xr.Dataset({name: xr.Variable(*spec) for name, spec in variables.items()})
    coords = {
        "cell": ("cell", np.arange(p.size)),
        "hs": ("cell", states.hs, {"units": "m"}),
        "tp": ("cell", states.tp, {"units": "s"}),
        "heading": ("cell", states.heading, {"units": "deg"}),
        "probability": ("cell", p, {"units": "1"}),
        "period": ("cell", states.period, {"units": "s", "kind": states.period_kind}),
        "years": ("years", years, {"units": "year"}),
        "quantile": ("quantile", quantiles),
        "moment": ("moment", [0, 1, 2, 4]),
        **structure_labels,
    }
    attrs: dict[str, Any] = {
        "law": law,
        "site_source": states.source,
        "site_period": states.period_kind,
        "year_s": YEAR,
        "spectrum": IrregularSea.of(scenario).spectrum,
        "gamma": IrregularSea.of(scenario).gamma,
    }
    if fatigue is not None:
        attrs |= detail_attributes(fatigue)
    return data.assign_coords(coords).assign_attrs(attrs)
