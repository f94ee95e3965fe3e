"""Monte Carlo campaigns: many seeds of a scenario's sea, statistics per seed.

Seed ``i`` of a scenario whose ``[sea] seed`` is ``s`` draws its waves from
``numpy.random.SeedSequence(entropy=s, spawn_key=(i,))`` (numpy keeps that
stream stable across versions), so seed ``i`` is the same realisation whatever
the batch, the thread count, the machine or the scheduler, and campaigns can
be extended with more seeds later. Each seed's connector loads are reduced in
Rust to max, min, mean and standard deviation over the record after the
start-up ramp; only the seeds in ``histories`` keep their time series.

Rust steps the seeds of a chunk in lock-step groups of 8 on one thread, one
seed a SIMD lane, so the model's coefficients are read once for 8 seeds; a
seed's arithmetic stays its own, so its results are bitwise the same whatever
group it falls in. A chunk's groups share its threads: a ``batch`` that is a
multiple of 8 per thread keeps every lane busy (a short last group is padded
with inert seeds, which cost as much as real ones).

The model is linear, so a seed's loads with the impacts are its loads in the
waves alone plus the impacts' response, which is the same for every seed: the
campaign steps each seed once, in the waves, and takes the statistics of both
cases, adding the impacts' response (computed once, by the same engine, with
the waves still) for the "waves+impact" case. The two agree with a run that
has the impact in its force to round-off.

Seeds run in chunks of ``batch``; with ``store`` (a folder) each finished
chunk is written there atomically, and a campaign started again with the same
arguments reuses the finished chunks and runs the rest. With a Dask
``client`` the chunks run on its workers.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from . import engine
from .errors import InputError
from .scenario import Scenario
from .simulate import DIRECTIONS, memory_lags, model_arrays, radiation_attributes, radiation_fit
from .structure import Structure
from .study import write_atomically

STATISTICS = ("max", "min", "mean", "std")
#: Records from this long (s) get the memory's passivity checked, and a warning
#: when its damping goes below this fraction of the largest of B.
LONG_RECORD = 1800.0
PASSIVITY_WARNING = -1e-3
#: With ``peaks``: the largest cycle peaks (seed, output, rank) and cycle counts (seed, output).
PEAK_RESULTS = ("peaks", "cycles")
CHUNK_FORMAT = "vlfs-campaign-chunk-2"


def seed_sequence(base: int, index: int) -> np.random.SeedSequence:
    """The seed sequence of campaign seed ``index`` (>= 0) for the scenario seed ``base``."""
    return np.random.SeedSequence(entropy=base, spawn_key=(index,))


def _seed_indices(seeds: int | Iterable[int]) -> list[int]:
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        if seeds <= 0:
            raise InputError(f"seeds must be a positive count, got {seeds}")
        return list(range(int(seeds)))
    indices = [int(s) for s in seeds]
    if not indices or any(s < 0 for s in indices) or len(set(indices)) != len(indices):
        raise InputError(f"seeds must be a non-empty list of distinct indices >= 0, got {indices}")
    return indices


def _harmonics(structure: Structure, scenario: Scenario, index: int) -> np.ndarray:
    """Complex amplitudes ``a_j exp(i phi_j) X_j`` (n_c, n_free) and frequencies of one seed."""
    waves = scenario.waves(seed_sequence(int(scenario.sea.get("seed", 0)), index))
    return waves.omega, structure.wave_phasors(waves)[:, structure.free]


def _impact_window(structure: Structure, scenario: Scenario, n_steps: int, dt: float):
    """First sample and the sampled generalized impact force (m, n_free) over the
    impacts' support, or ``(0, None)`` without impacts."""
    impacts = scenario.impact_loads()
    if not impacts:
        return 0, None
    t = np.arange(n_steps) * dt
    force = np.zeros((n_steps, structure.n_dof))
    for impact in impacts:
        force += np.outer(
            impact.factor(t), structure.point_load(impact.module, impact.position, impact.force)
        )
    active = np.flatnonzero(np.any(force != 0.0, axis=1))
    if active.size == 0:
        return 0, None
    first, last = active[0], active[-1] + 1
    return int(first), np.ascontiguousarray(force[first:last][:, structure.free])


def _digest(arguments: dict[str, Any], previous: str = "") -> str:
    """SHA-256 of a campaign call's arguments: any change of model, schedule or
    waves changes it, so a checkpoint is reused only for the very same work."""
    digest = hashlib.sha256(previous.encode())
    for key in sorted(arguments):
        value = arguments[key]
        digest.update(key.encode())
        digest.update(value.tobytes() if isinstance(value, np.ndarray) else repr(value).encode())
    return digest.hexdigest()


class _Campaign:
    """Everything the chunks of one campaign share: the model in the waves and,
    with impacts, the impacts' output response from its first sample on."""

    def __init__(self, scenario: Scenario, duration: float) -> None:
        self.scenario = scenario
        self.structure = scenario.structure()
        self.dt = scenario.time["dt"]
        self.n_steps = round(duration / self.dt) + 1
        self.ramp = float(scenario.time.get("ramp", 0.0))
        self.discard = min(int(np.ceil(self.ramp / self.dt)), self.n_steps - 1)
        self.model = model_arrays(self.structure, scenario)
        if self.model["scheme"] == "rk4":
            raise InputError(
                f'{scenario.source}: [solver] scheme = "rk4" (explicit, for cross-checks with '
                'WEC-Sim) is for vlfs.simulate; campaigns use "newmark" or "generalized-alpha"'
            )
        self.scheme = engine.scheme_from_name(
            self.model.pop("scheme"),
            beta=self.model.pop("beta"),
            gamma=self.model.pop("gamma"),
            rho_inf=self.model.pop("rho_inf"),
        )
        self.fit = radiation_fit(scenario, self.model["kernel"])
        self.engine = engine.Model(
            self.model["mass"],
            self.model["stiffness"],
            self.dt,
            damping=self.model["damping"],
            kernel=self.model["kernel"],
            state_space=self.fit,
            output_displacement=self.model["output_displacement"],
            output_velocity=self.model["output_velocity"],
            scheme=self.scheme,
        )
        self.cases = ["waves", "waves+impact"] if scenario.impacts else ["waves"]
        self.offset_start, self.offset = self._impact_response()

    def schedule(self) -> dict[str, Any]:
        """What every seed's results depend on besides its waves (a checkpoint's key)."""
        fit = {} if self.fit is None else dict(a=self.fit.a, b=self.fit.b, c=self.fit.c)
        shared = dict(
            self.model,
            **fit,
            scheme=self.scheme,
            dt=self.dt,
            n_steps=self.n_steps,
            ramp=self.ramp,
            discard=self.discard,
            offset_start=self.offset_start,
            offset_output=self.offset,
        )
        return {k: v for k, v in shared.items() if v is not None}

    def engine_schedule(self, peaks: int) -> engine.Schedule:
        """The engine's schedule of every seed, keeping ``peaks`` cycle peaks."""
        return engine.Schedule(
            self.n_steps,
            ramp=self.ramp,
            discard=self.discard,
            offset_start=self.offset_start,
            offset=self.offset,
            peaks=peaks,
        )

    def _impact_response(self) -> tuple[int, np.ndarray | None]:
        """First sample and the connector outputs (m, n_outputs) from there on of
        the impacts alone, by one run of the engine (a campaign's lock-step group
        would cost eight seeds for this one); ``(0, None)`` without impacts."""
        if not self.scenario.impacts:
            return 0, None
        start, force = _impact_window(self.structure, self.scenario, self.n_steps, self.dt)
        if force is None:  # impacts that never push
            return 0, np.zeros((1, self.model["output_displacement"].shape[0]))
        full = np.zeros((self.n_steps, force.shape[1]))
        full[start : start + force.shape[0]] = force
        still = self.engine.simulate(full, store_states=False)
        return start, np.ascontiguousarray(still.output[start:])

    def with_impacts(self, history: np.ndarray) -> np.ndarray:
        """A seed's recorded waves-only outputs (n_steps, n_outputs) plus the impacts'."""
        shifted = history.copy()
        shifted[self.offset_start :] += self.offset
        return shifted

    def arguments(self, indices: Sequence[int]) -> dict[str, np.ndarray]:
        """The waves of the seeds ``indices``: ``omega`` (n_seeds, n_c) in rad/s and
        the complex force ``amplitude`` (n_seeds, n_c, n_free) in N and N m."""
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            parts = [_harmonics(self.structure, self.scenario, i) for i in indices]
        if caught:  # one line for the campaign rather than one per seed
            warnings.warn(
                f"{len(caught)} warnings while building the seeds' excitation, "
                f"e.g.: {caught[0].message}",
                stacklevel=3,
            )
        return dict(
            omega=np.stack([p[0] for p in parts]), amplitude=np.stack([p[1] for p in parts])
        )


def _run_chunk(
    shared: dict[str, Any],
    seeds: engine.SeedWaves,
    threads: int,
    record: list[bool],
    progress: Any = None,
) -> dict[str, Any]:
    """One call of the engine's campaign (also what a Dask worker runs): the
    ``model`` and ``schedule`` of ``shared`` on ``seeds``."""
    return shared["model"].run_seeds(
        seeds, shared["schedule"], threads=threads, record=record, progress=progress
    )


def _write_chunk(
    path: Path, values: dict[str, Any], indices: Sequence[int], fingerprint: str
) -> None:
    dims = {"peaks": ("case", "seed", "output", "rank")}
    data = xr.Dataset(
        {
            name: (dims.get(name, ("case", "seed", "output")), values[name])
            for name in _results(values)
        },
        coords={"seed": list(indices)},
        attrs={"format": CHUNK_FORMAT, "fingerprint": fingerprint},
    )
    write_atomically(data, path)


def _read_chunk(path: Path, indices: Sequence[int], fingerprint: str) -> dict[str, np.ndarray]:
    try:
        with xr.open_dataset(path, engine="h5netcdf") as opened:
            data = opened.load()
    except Exception as err:  # any failure to read is a corrupt chunk
        raise InputError(
            f"corrupt checkpoint {path}: cannot be read ({err}); delete it to run its seeds again"
        ) from None
    if (
        data.attrs.get("format") != CHUNK_FORMAT
        or data.attrs.get("fingerprint") != fingerprint
        or list(data.seed.values) != list(indices)
    ):
        raise InputError(
            f"checkpoint {path} belongs to another campaign (scenario, duration, seeds "
            "or peaks differ); use another store or delete it"
        )
    values = {name: data[name].values for name in _results(data)}
    if not all(np.all(np.isfinite(values[name])) for name in STATISTICS):
        raise InputError(f"corrupt checkpoint {path}: non-finite statistics; delete it")
    return values


def _results(values: Any) -> tuple[str, ...]:
    """The result names a chunk holds: the statistics, and the peaks if asked for."""
    return STATISTICS + (PEAK_RESULTS if "peaks" in values else ())


def _check_passivity(scenario: Scenario, duration: float) -> None:
    """Warns when the truncated memory's damping is negative enough for slow modes
    to grow over a long record (see ``HydroDB.kernel_report``); a passive
    state-space fit cannot do that, and is not checked."""
    solver = scenario.solver
    if solver.get("radiation") == "state-space" and solver.get("state_space_passive", True):
        return
    memory = float(memory_lags(scenario)[-1])
    report = scenario.structure().hydro.kernel_report(memory, dt=scenario.time["dt"])
    if report.passivity < PASSIVITY_WARNING:
        warnings.warn(
            f"{scenario.source}: the {memory:g}-s memory is not passive: its damping goes "
            f"down to {report.passivity:.2g} of the largest B (at "
            f"{report.passivity_omega:.2g} rad/s), so slow modes can grow over a "
            f"{duration:g}-s record; lengthen [solver] memory (HydroDB.kernel_report "
            'measures it), use radiation = "state-space" (made passive) or check the '
            "loads for drift",
            stacklevel=3,
        )


def montecarlo(
    scenario: Scenario,
    seeds: int | Iterable[int],
    *,
    duration: float | None = None,
    batch: int | None = None,
    threads: int | None = None,
    client: Any = None,
    store: str | Path | None = None,
    histories: Iterable[int] = (),
    peaks: int = 0,
    progress: bool | None = None,
) -> xr.Dataset:
    """Statistics of the connector loads over many seeds of a single-heading scenario.

    Parameters
    ----------
    seeds : int or iterable of int
        A count ``N`` (seeds 0 .. N-1) or the seed indices to run.
    duration : float, optional
        Record length per seed (s); default the scenario's ``[time] duration``.
    batch : int, optional
        Seeds per chunk (default 16): the unit of checkpointing and of Dask tasks,
        stepped in groups of 8 a thread.
    threads : int, optional
        Rust threads per chunk (default: the machine's cores; 1 on Dask workers).
    client : dask.distributed.Client, optional
        Run the chunks on this client's workers.
    store : path, optional
        Checkpoint folder: finished chunks are kept there and reused on restart.
    histories : iterable of int
        Seeds whose connector-force time series are kept (``connector_force``).
    peaks : int
        Keep each seed's ``peaks`` largest cycle peaks per connector and direction
        (``peaks``, with a ``rank`` dimension, descending; NaN where a record has
        fewer cycles) and the number of cycles (``cycles``). A peak is the maximum
        of the load between two successive zero up-crossings, the level the linear
        model's response oscillates about; reduced in Rust, memory stays flat. A
        load with a large static part (none in this linear model) or one that is
        round-off only (y at 0 deg on a symmetric case) gives few or meaningless
        cycles.
    progress : bool, optional
        A progress bar with ETA; default: on when stderr is a terminal.

    Returns
    -------
    xarray.Dataset
        ``max``, ``min``, ``mean``, ``std`` (seed, connector, direction) in N, over each
        record after the ramp; a scenario with impacts adds a leading ``case``
        dimension ("waves", "waves+impact"), one without has ``case = "waves"`` as a
        scalar coordinate; attributes hold the scenario and the seed derivation.
        With ``peaks``, also ``peaks`` (..., rank) and ``cycles``.
    """
    from tqdm.auto import tqdm

    from . import __version__

    heading = scenario.single_heading()
    indices = _seed_indices(seeds)
    duration = float(scenario.time["duration"] if duration is None else duration)
    if not (np.isfinite(duration) and duration > scenario.time["dt"]):
        raise InputError(f"duration must exceed dt ({scenario.time['dt']} s), got {duration}")
    batch = 16 if batch is None else int(batch)
    if batch < 1:
        raise InputError(f"batch must be >= 1, got {batch}")
    threads = (os.cpu_count() or 1) if threads is None else int(threads)
    if isinstance(peaks, bool) or not isinstance(peaks, (int, np.integer)) or peaks < 0:
        raise InputError(f"peaks must be an int >= 0, got {peaks!r}")
    if peaks > round(duration / scenario.time["dt"]) // 2:
        raise InputError(
            f"peaks = {peaks} is more than a record of {duration} s at dt = "
            f"{scenario.time['dt']} s can have (one cycle takes at least two steps)"
        )
    names = STATISTICS + (PEAK_RESULTS if peaks else ())
    keep = set(int(h) for h in histories)
    if keep - set(indices):
        raise InputError(f"histories {sorted(keep - set(indices))} are not among the seeds run")
    if not scenario.connectors:
        raise InputError(f"{scenario.source}: a campaign needs at least one [[connector]]")
    for k, impact in enumerate(scenario.impacts):
        if impact["start"] + impact["duration"] > duration:
            raise InputError(
                f"{scenario.source}: [[impact]] #{k + 1} ends at "
                f"{impact['start'] + impact['duration']} s, after the campaign's "
                f"duration of {duration} s"
            )
    if duration >= LONG_RECORD:
        _check_passivity(scenario, duration)
    store_path = None if store is None else Path(store)
    if store_path is not None:
        store_path.mkdir(parents=True, exist_ok=True)

    campaign = _Campaign(scenario, duration)
    cases = campaign.cases
    chunks = [indices[k : k + batch] for k in range(0, len(indices), batch)]
    shared_digest = _digest(dict(campaign.schedule(), peaks=int(peaks)), __version__)
    shared = {"model": campaign.engine, "schedule": campaign.engine_schedule(int(peaks))}
    pieces: dict[int, dict[str, np.ndarray]] = {}
    recorded: dict[tuple[str, int], np.ndarray] = {}
    bar = tqdm(
        total=len(indices),
        unit="seed",
        disable=None if progress is None else not progress,
        desc="seeds",
    )
    try:
        todo = []
        for number, chunk in enumerate(chunks):
            arguments = campaign.arguments(chunk)
            fingerprint = _digest(arguments, shared_digest)
            path = (
                None
                if store_path is None
                else store_path / f"seeds-{chunk[0]:07d}-{chunk[-1]:07d}.nc"
            )
            if path is not None and path.exists() and not (keep & set(chunk)):
                pieces[number] = _read_chunk(path, chunk, fingerprint)
                bar.update(len(chunk))
            else:
                todo.append((number, chunk, path, arguments, fingerprint))

        def finish(number, chunk, path, fingerprint, values):
            pieces[number] = {name: values[name] for name in names}
            for seed_position, history in values["histories"].items():
                seed = chunk[int(seed_position)]
                recorded[("waves", seed)] = history
                if campaign.offset is not None:
                    recorded[("waves+impact", seed)] = campaign.with_impacts(history)
            if path is not None:
                _write_chunk(path, values, chunk, fingerprint)

        if client is None:
            for number, chunk, path, arguments, fingerprint in todo:
                values = _run_chunk(
                    shared,
                    engine.SeedWaves(**arguments),
                    threads,
                    [i in keep for i in chunk],
                    progress=bar.update,
                )
                finish(number, chunk, path, fingerprint, values)
        else:
            from dask.distributed import as_completed

            shared_future = client.scatter(shared, broadcast=True)
            futures = {
                client.submit(
                    _run_chunk,
                    shared_future,
                    engine.SeedWaves(**arguments),
                    1,
                    [i in keep for i in chunk],
                    pure=False,
                ): (number, chunk, path, fingerprint)
                for number, chunk, path, arguments, fingerprint in todo
            }
            for future in as_completed(futures):
                number, chunk, path, fingerprint = futures[future]
                finish(number, chunk, path, fingerprint, future.result())
                bar.update(len(chunk))
    finally:
        bar.close()
    results = {
        name: np.concatenate([pieces[k][name] for k in range(len(chunks))], axis=1)
        for name in names
    }

    structure = campaign.structure
    n_conn = len(structure.connectors)
    dims = ("case", "seed", "connector", "direction")
    data = xr.Dataset(
        {
            name: (
                dims,
                results[name].reshape(len(cases), len(indices), n_conn, 3),
                {"units": "N"},
            )
            for name in STATISTICS
        },
        coords={
            "case": cases,
            "seed": indices,
            "connector": [c.name for c in structure.connectors],
            "direction": list(DIRECTIONS),
        },
        attrs={
            "title": scenario.title,
            "heading_deg": heading,
            "duration_s": duration,
            "dt_s": campaign.dt,
            "statistics_after_s": campaign.discard * campaign.dt,
            "seed_derivation": "numpy.random.SeedSequence(entropy=[sea] seed, spawn_key=(i,))",
            "base_seed": int(scenario.sea.get("seed", 0)),
            **radiation_attributes(scenario, campaign.fit),
            "vlfs_version": __version__,
            "scenario": scenario.text,
        },
    )
    if peaks:
        shape = (len(cases), len(indices), n_conn, 3)
        data["peaks"] = xr.DataArray(
            results["peaks"].reshape(*shape, peaks),
            dims=(*dims, "rank"),
            coords={"rank": np.arange(1, peaks + 1)},
            attrs={"units": "N", "definition": "largest maxima between zero up-crossings"},
        )
        data["cycles"] = xr.DataArray(
            results["cycles"].reshape(shape),
            dims=dims,
            attrs={"definition": "complete zero up-crossing cycles in the record"},
        )
    if recorded:
        t = np.arange(campaign.n_steps) * campaign.dt
        kept = sorted({seed for _, seed in recorded})
        history = np.full((len(cases), len(kept), t.size, n_conn, 3), np.nan)
        for (case, seed), values in recorded.items():
            history[cases.index(case), kept.index(seed)] = values.reshape(t.size, n_conn, 3)
        data["connector_force"] = xr.DataArray(
            history,
            dims=("case", "history_seed", "time", "connector", "direction"),
            coords={"history_seed": kept, "time": t},
            attrs={"units": "N"},
        )
    return data.squeeze("case") if len(cases) == 1 else data
