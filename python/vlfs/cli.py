"""Command line: ``vlfs run``, ``montecarlo``, ``extremes``, ``plot``, ``rao``, ``spectral``,
``longterm``, ``fatigue``, ``example``, ``schema``, ``bem`` and ``demo``."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np
import xarray as xr

from . import __version__
from .atomic import check_file_target, check_folder_target, write_atomically, write_netcdf
from .declarations import Where
from .errors import VlfsError
from .provenance import provenance

if TYPE_CHECKING:
    from .fatigue import FatigueDetail, FatigueTable
    from .scenario import Scenario

#: The figures of `vlfs longterm`, written next to its output.
FIGURES = ("contributions", "exceedance", "spectra")


def _default_output(scenario: Path, suffix: str) -> Path:
    """``SCENARIO`` + ``suffix`` in the current folder (``paper.nc`` for ``builtin:paper``)."""
    return Path(Path(str(scenario).removeprefix("builtin:")).with_suffix(suffix).name)


def _run(args: argparse.Namespace) -> int:
    from .load_cases import run_load_cases, ship_table, summary_table
    from .plots import plot_connector_loads
    from .scenario import Scenario

    output = check_file_target(
        args.output or _default_output(args.scenario, ".nc"), inputs=[args.scenario]
    )
    if args.plot:
        check_folder_target(args.plot)
    scenario = Scenario.from_toml(args.scenario)
    data = run_load_cases(scenario)
    path = write_netcdf(data, output)
    print(summary_table(data))
    ships = ship_table(data)
    if ships:
        print(ships)
    print(f"wrote {path}")
    if args.plot:
        for figure in plot_connector_loads(data, Path(args.plot)):
            print(f"wrote {figure}")
    return 0


def _connect(address: str):
    """A Dask client for ``address``, or a clear error within a few seconds."""
    try:
        from dask.distributed import Client
    except ImportError as err:
        raise VlfsError("--scheduler needs Dask: pip install 'vlfs[distributed]'") from err
    try:
        return Client(address, timeout="5s")
    except (OSError, TimeoutError) as err:
        raise VlfsError(f"cannot reach the Dask scheduler at {address} within 5 s: {err}") from None


def _montecarlo(args: argparse.Namespace) -> int:
    from .load_cases import campaign_ship_table
    from .montecarlo import montecarlo
    from .scenario import Scenario

    scenario = Scenario.from_toml(args.scenario)
    output = check_file_target(
        args.output or _default_output(args.scenario, ".campaign.nc"),
        inputs=[p for p in (args.scenario, args.fatigue) if p is not None],
    )
    fatigue = _fatigue_detail(args, *_fatigue_source(args, scenario), required=False)
    store = check_folder_target(args.store or output.with_name(output.name + ".store"))
    client = _connect(args.scheduler) if args.scheduler else None
    runs = []
    try:
        for h in scenario.headings:
            folder = Path(store) / f"heading_{h:g}"
            run = montecarlo(
                scenario.with_heading(h),
                args.seeds,
                duration=args.duration,
                batch=args.batch,
                threads=args.threads,
                client=client,
                store=folder,
                peaks=args.peaks,
                fatigue=False if fatigue is None else fatigue,
                hysteresis=args.hysteresis,
            )
            reused = run.attrs.pop("seeds_from_store")
            if reused:
                print(f"heading {h:g} deg: resumed from {folder}, {reused} of {args.seeds} seeds")
            runs.append(run)
    finally:
        if client is not None:
            client.close()
    runs = [run if "case" in run.dims else run.expand_dims("case") for run in runs]
    data = xr.concat(runs, dim="heading", combine_attrs="drop_conflicts").assign_coords(
        heading=("heading", scenario.headings, {"units": "deg"})
    )
    data.attrs.update(provenance())
    write_netcdf(data, output)
    peak = data["max"].max("seed") / 1e6
    print(f"{'heading':>7} {'case':>12} {'conn':>5} {'dir':>3} {'max over seeds MN':>18}")
    for h in data.heading.values:
        for case in data.case.values:
            for c in data.connector.values:
                for d in data.direction.values:
                    value = float(peak.sel(heading=h, case=case, connector=c, direction=d))
                    print(f"{h:7.1f} {case:>12} {c:>5} {d:>3} {value:18.3f}")
    ships = campaign_ship_table(data)
    if ships:
        print(ships)
    if "annual_damage" in data:
        print("rainflow fatigue of the seeds' records, their mean damage scaled to a year:")
        print("\n".join(_fatigue_lines(data)))
    print(f"wrote {output}")
    return 0


def _read(path: Path, what: str) -> xr.Dataset:
    """A NetCDF file written by vlfs, loaded; unreadable files are a message."""
    try:
        with xr.open_dataset(path, engine="h5netcdf") as data:
            return data.load()
    except (OSError, ValueError) as err:
        raise VlfsError(f"{path}: cannot be read as a {what} file: {err}") from None


def _extremes(args: argparse.Namespace) -> int:
    from tqdm.auto import tqdm

    from .extremes import fit_maxima, plot_fit, return_level_interval

    if not args.records >= 1:
        raise VlfsError(f"--records must be at least 1 record, got {args.records:g}")
    if args.resamples < 10:
        raise VlfsError(f"--resamples must be at least 10, got {args.resamples}")
    folder = check_folder_target(args.output)
    data = _read(args.campaign, "campaign")
    if "max" not in data or "seed" not in data.dims:
        raise VlfsError(f"{args.campaign}: not a `vlfs montecarlo` file (no max by seed)")
    if "case" not in data.dims:
        data = data.expand_dims("case")
    for name, values in (("--connector", args.connector), ("--direction", args.direction)):
        dim = name[2:]
        if values not in [str(v) for v in data[dim].values]:
            raise VlfsError(
                f"{name}: {values!r} is not in the file's {list(map(str, data[dim].values))}"
            )
    folder.mkdir(parents=True, exist_ok=True)
    print(
        f"{args.law} fit of per-seed maxima (MN), {args.connector} {args.direction}, "
        f"return level of {args.records:g} records with a 90% interval "
        f"({args.resamples} bootstrap refits)"
    )
    headings = data.heading.values if "heading" in data.dims else [None]
    cases = [(h, c) for h in headings for c in data.case.values]
    for heading, case in tqdm(cases, desc="fits", unit="case", disable=None, leave=False):
        peak = data["max"].sel(case=case, connector=args.connector, direction=args.direction)
        if heading is not None:
            peak = peak.sel(heading=heading)
        maxima = peak.values / 1e6
        fit = fit_maxima(maxima, args.law)
        level, low, high = return_level_interval(
            maxima, args.records, args.law, resamples=args.resamples
        )
        label = f"heading {heading:g} deg, {case}" if heading is not None else str(case)
        print(
            f"  {label}: {maxima.size} seeds, most probable maximum "
            f"{fit.most_probable_maximum():.2f}, "
            f"return level {level:.2f} ({low:.2f}-{high:.2f})"
        )
        stem = f"extremes_{args.connector}_{args.direction}_{case.replace('+', '_')}"
        if heading is not None:
            stem += f"_heading_{heading:g}"
        figure = plot_fit(
            maxima,
            fit,
            folder / f"{stem}.png",
            label=f"max {args.connector} {args.direction} (MN)",
            title=f"{args.connector} {args.direction}, {label}: {args.law} fit",
        )
        print(f"  wrote {figure}")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from .plots import plot_comparison, plot_connector_loads

    runs = {}
    stems = [p.stem for p in args.results]
    for path in args.results:
        data = _read(path, "results")
        if not {"connector_force", "heading", "case"} <= set(data.variables):
            raise VlfsError(
                f"{path}: not a `vlfs run` results file (no connector_force by heading and case)"
            )
        unknown = set(args.connector or []) - {str(c) for c in data.connector.values}
        if unknown:
            raise VlfsError(
                f"--connector: unknown {sorted(unknown)}; {path} has "
                f"{[str(c) for c in data.connector.values]}"
            )
        runs[path.stem if stems.count(path.stem) == 1 else str(path)] = data
    folder = check_folder_target(args.output)
    if len(runs) == 1:
        if args.case is not None:
            raise VlfsError("--case chooses the case of a comparison: give two results files")
        figures = plot_connector_loads(next(iter(runs.values())), folder, args.connector)
    else:
        try:
            figures = plot_comparison(runs, folder, args.connector, args.case)
        except ValueError as err:
            raise VlfsError(f"{' and '.join(map(str, args.results))}: {err}") from None
    for figure in figures:
        print(f"wrote {figure}")
    return 0


def _rao(args: argparse.Namespace) -> int:
    from .frequency import rao
    from .scenario import Scenario

    if args.count < 1 or not 0 < args.omega_min <= args.omega_max:
        raise VlfsError("--count must be >= 1 and 0 < --omega-min <= --omega-max")
    output = check_file_target(
        args.output or _default_output(args.scenario, ".rao.nc"), inputs=[args.scenario]
    )
    scenario = Scenario.from_toml(args.scenario)
    omega = np.linspace(args.omega_min, args.omega_max, args.count)
    results = []
    for heading in scenario.headings:
        result = rao(scenario.with_heading(heading), omega)
        results.append(result)
        names = [f"{c}.{d}" for c in result.connector.values for d in result.direction.values]
        print(
            f"heading {heading:g} deg: connector force per metre of wave amplitude, "
            "|F| (MN/m) and phase (deg, exp(+i w t), wave at the origin)"
        )
        print(f"{'omega':>7} " + " ".join(f"{n:>16}" for n in names))
        for k, w in enumerate(omega):
            loads = result.connector_force.values[k].ravel()
            cells = [f"{abs(f) / 1e6:9.3f} {np.degrees(np.angle(f)):6.1f}" for f in loads]
            print(f"{w:7.3f} " + " ".join(cells))
    data = xr.concat(results, dim="heading", combine_attrs="drop_conflicts")
    data = data.assign_coords(heading=("heading", scenario.headings, {"units": "deg"}))
    written = xr.Dataset(attrs={**data.attrs, **provenance(), "scenario": scenario.text})
    for name, values in data.data_vars.items():
        units = values.attrs.get("units", "")
        written[f"{name}_magnitude"] = abs(values).assign_attrs(units=units)
        written[f"{name}_phase"] = xr.apply_ufunc(np.angle, values).assign_attrs(
            units="rad", convention="exp(+i omega t), wave elevation at the origin"
        )
    write_netcdf(written, output)
    print(f"wrote {output}")
    return 0


def _spectral(args: argparse.Namespace) -> int:
    from .scenario import Scenario
    from .spectral import spectral

    output = check_file_target(
        args.output or _default_output(args.scenario, ".spectral.nc"), inputs=[args.scenario]
    )
    scenario = Scenario.from_toml(args.scenario)
    duration = scenario.time.duration if args.duration is None else args.duration
    results = []
    for heading in scenario.headings:
        result = spectral(scenario.with_heading(heading), duration=duration)
        results.append(result)
        print(
            f"heading {heading:g} deg: connector loads of the linear model, maxima in "
            f"{duration:g} s (Rice, independent up-crossings)"
        )
        print(f"{'conn':>6} {'dir':>3} {'std MN':>9} {'Tz s':>6} {'eps':>5} {'MPM MN':>9}")
        for c, connector in enumerate(result.connector.values):
            for d, direction in enumerate(result.direction.values):
                cell = (c, d)
                std = result.connector_force_std.values[cell] / 1e6
                period = result.connector_force_zero_upcrossing_period.values[cell]
                bandwidth = result.connector_force_bandwidth.values[cell]
                mpm = result.connector_force_most_probable_maximum.values[cell] / 1e6
                print(
                    f"{connector:>6} {direction:>3} {std:9.3f} {period:6.2f} "
                    f"{bandwidth:5.2f} {mpm:9.3f}"
                )
    data = xr.concat(results, dim="heading", combine_attrs="drop_conflicts")
    data = data.assign_coords(heading=("heading", scenario.headings, {"units": "deg"}))
    write_netcdf(data.assign_attrs(**provenance(), scenario=scenario.text), output)
    print(f"wrote {output}")
    return 0


class _Option(Where):
    """Where a command-line option's value is, for messages: ``--name``."""

    def at(self, key: str | None = None) -> str:
        return self.label


def _fatigue_options(args: argparse.Namespace) -> dict[str, Any]:
    """The ``[fatigue]`` keys given as options, checked as the table's are."""
    from .declarations import declared_keys
    from .fatigue import FatigueTable

    given = {}
    for name, (declared, _) in declared_keys(FatigueTable).items():
        value = getattr(args, name, None)
        if value is not None:
            where = _Option("the command line", "--" + name.replace("_", "-"))
            given[name] = declared.kind.check(where, name, value)
    return given


def _fatigue_detail(
    args: argparse.Namespace, table: FatigueTable | None, source: str, *, required: bool
) -> FatigueDetail | None:
    """The fatigue detail of ``table`` (``source``'s ``[fatigue]``), or of the
    ``--fatigue`` file's, with the keys given as options replacing its own; None
    when there is neither a table nor ``--stress-per-load`` and it is not
    ``required``."""
    import dataclasses

    from .fatigue import FatigueDetail, FatigueTable

    given = _fatigue_options(args)
    if table is None and "stress_per_load" not in given:
        if not required and not given:
            return None
        options = f"{sorted('--' + n.replace('_', '-') for n in given)} need" if given else "give"
        raise VlfsError(
            f"{source}: has no [fatigue] table; {options} --stress-per-load X Y Z (Pa/N) "
            "or --fatigue FILE (a TOML file with a [fatigue] table)"
        )
    table = FatigueTable(**given) if table is None else dataclasses.replace(table, **given)
    return FatigueDetail.from_table(table)


def _fatigue_lines(data: xr.Dataset) -> list[str]:
    """The fatigue results of ``data`` (:func:`vlfs.fatigue.fatigue_results`) as a
    table: one row per load (and heading and case, when there are several)."""
    damage = data.annual_damage
    lead = [d for d in damage.dims if d not in ("connector", "direction")]
    life = data.attrs["design_life_years"]
    lines = [
        f"fatigue on {data.attrs['sn_curve']} over a {life:g}-year design life, design "
        f"fatigue factor {data.attrs['design_fatigue_factor']:g}; damage-equivalent loads "
        f"of {data.attrs['reference_cycles']:g} cycles, m = {data.attrs['del_slope']:g}",
        " ".join(f"{d:>12}" for d in lead)
        + ("" if not lead else " ")
        + f"{'conn':>6} {'dir':>3} {'damage/yr':>10} {'life yr':>10} "
        + f"{'design D':>10} {'DEL MN':>9}",
    ]
    for index in np.ndindex(*damage.shape):
        at = dict(zip(damage.dims, index, strict=True))
        label = " ".join(
            f"{data[d].values[at[d]]:>12g}"
            if data[d].dtype.kind == "f"
            else f"{data[d].values[at[d]]!s:>12}"
            for d in lead
        )
        row = data.isel(at)
        lines.append(
            (label + " " if lead else "")
            + f"{row.connector.values!s:>6} {row.direction.values!s:>3} "
            f"{float(row.annual_damage):10.3e} {float(row.fatigue_life):10.4g} "
            f"{float(row.design_damage):10.3e} {float(row.damage_equivalent_load) / 1e6:9.4g}"
        )
    return lines


def _longterm(args: argparse.Namespace) -> int:
    from .longterm import longterm
    from .longterm_time import nonlinear_places
    from .plots import plot_cell_contributions, plot_exceedance, plot_response_spectra
    from .scenario import Scenario
    from .site import read_site
    from .spectral import SpectralModel

    output = check_file_target(
        args.output or _default_output(args.scenario, ".longterm.nc"),
        inputs=[p for p in (args.scenario, args.site, args.fatigue) if p is not None],
    )
    stem = output.name.removesuffix(".nc")
    figures = [output.with_name(f"{stem}_{name}.png") for name in FIGURES]
    for figure in figures:
        check_file_target(figure)
    store = check_folder_target(args.store) if args.store is not None else None
    scenario = Scenario.from_toml(args.scenario)
    analysis = args.analysis
    if analysis == "auto":
        analysis = "time-domain" if nonlinear_places(scenario) else "spectral"
    if analysis == "time-domain" and args.method is not None:
        why = " (the model is nonlinear)" if args.analysis == "auto" else ""
        raise VlfsError(
            f"--method {args.method} is the stress-range distribution of spectral cells; "
            f"this long term's cells are time-domain{why}, whose fatigue counts the "
            "records' cycles by rainflow (leave --method out)"
        )
    site = read_site(args.site) if args.site is not None else None
    fatigue = _fatigue_detail(args, *_fatigue_source(args, scenario), required=False)
    client = _connect(args.scheduler) if args.scheduler else None
    try:
        data = longterm(
            scenario,
            site,
            years=args.years,
            law=args.law,
            fatigue=fatigue,
            threads=args.threads,
            client=client,
            store=store,
            method=analysis,
            seeds=args.seeds,
            duration=args.duration,
            hysteresis=args.hysteresis,
        )
    finally:
        if client is not None:
            client.close()
    reused = data.attrs.pop("cells_from_store")
    if reused:
        print(f"resumed from {store}, {reused} of {data.sizes['cell']} cells")
    write_netcdf(data.assign_attrs(**provenance(), scenario=scenario.text), output)
    longest = float(data.years.values[-1])
    timed = data.attrs.get("method") == "time-domain"
    how = (
        f"{data.attrs['seeds']} seeds of {data.attrs['record_s']:g} s a cell, Gumbel record maxima"
        if timed
        else f"the linear model ({data.attrs['law']} maxima)"
    )
    print(f"{data.sizes['cell']} sea states; connector loads of {how}, N-year loads in MN")
    spans = " ".join(f"{f'{y:g} yr':>9}" for y in data.years.values)
    print(f"{'conn':>6} {'dir':>3} {spans}")
    for connector in data.connector.values:
        for direction in data.direction.values:
            pick = {"connector": connector, "direction": direction}
            loads = data.long_term_load.sel(pick).values / 1e6
            print(f"{connector:>6} {direction:>3} " + " ".join(f"{v:9.3f}" for v in loads))
    if "annual_damage" in data:
        print("\n".join(_fatigue_lines(data)))
    print(f"wrote {output}")
    first = str(data.connector.values[0])
    share = data.exceedance_contribution.sel(years=longest, connector=first, direction="x")
    written = [
        plot_cell_contributions(data, figures[0], first, "x", longest),
        plot_exceedance(data, figures[1]),
    ]
    if not timed:  # the response spectra are the linear model's
        cell = data.isel(cell=int(np.argmax(share.values)))
        sea = SpectralModel.of(scenario.with_heading(float(cell.heading)))
        spectra = sea.statistics(scenario.time.duration, hs=float(cell.hs), tp=float(cell.tp))
        written.append(plot_response_spectra(spectra, figures[2]))
    for figure in written:
        print(f"wrote {figure}")
    return 0


def _fatigue_source(
    args: argparse.Namespace, scenario: Scenario
) -> tuple[FatigueTable | None, str]:
    """The ``[fatigue]`` table to start from (the ``--fatigue`` file's, else the
    scenario's) and the file it comes from."""
    from .fatigue import read_fatigue_table

    if args.fatigue is not None:
        names = [c.name for c in scenario.connectors]
        return read_fatigue_table(args.fatigue, names), str(args.fatigue)
    return scenario.fatigue, scenario.source


def _fatigue(args: argparse.Namespace) -> int:
    from .fatigue import fatigue_table, history_fatigue, read_fatigue_table
    from .load_cases import after_ramp
    from .longterm import longterm
    from .scenario import Scenario
    from .site import SiteTable

    given = args.input
    output = check_file_target(
        args.output or _default_output(given, ".fatigue.nc"),
        inputs=[p for p in (given, args.fatigue) if p is not None],
    )
    if str(given).endswith(".nc"):
        data = _read(given, "results")
        force = data.get("connector_force")
        if (
            force is None
            or not {"time", "connector", "direction"} <= set(force.dims)
            or not {"dt_s", "ramp_s"} <= set(data.attrs)
        ):
            raise VlfsError(
                f"{given}: not a `vlfs run` results file (no connector_force history); "
                "give its results, or a scenario for the spectral fatigue of its sea"
            )
        connectors = [str(c) for c in data.connector.values]
        table: FatigueTable | None
        if args.fatigue is not None:
            table, source = read_fatigue_table(args.fatigue, connectors), str(args.fatigue)
        else:
            source = f"{given} (its scenario)"
            table = fatigue_table(str(data.attrs.get("scenario", "")), source, connectors)
        detail = _fatigue_detail(args, table, source, required=True)
        assert detail is not None
        kept = after_ramp(data)
        results = history_fatigue(kept.connector_force, detail)
        kind = (
            f"rainflow counts of the histories from t = {float(kept.time[0]):g} s (after "
            f"the {float(data.attrs['ramp_s']):g} s ramp), {results.attrs['record_s']:g} s, "
            "as if repeated all year"
        )
        text = str(data.attrs.get("scenario", ""))
    else:
        scenario = Scenario.from_toml(given)
        detail = _fatigue_detail(args, *_fatigue_source(args, scenario), required=True)
        assert detail is not None
        hs, tp, spectrum = scenario.sea.hs, scenario.sea.tp, scenario.sea.spectrum
        if hs is None or tp is None or spectrum not in ("jonswap", "pm"):
            raise VlfsError(
                f"{scenario.source}: [sea] spectrum = {spectrum!r}: the spectral fatigue of "
                'a scenario is for an irregular sea ("jonswap" or "pm"); give the results '
                "of `vlfs run` for the rainflow of its histories"
            )
        parts = []
        for heading in scenario.headings:
            one = scenario.with_heading(heading)
            cell = SiteTable(cells=((float(hs), float(tp), 1.0),))
            lt = longterm(
                one, cell, years=(1.0,), fatigue=detail, threads=args.threads, method="spectral"
            )
            names = ["annual_damage", "fatigue_life", "design_damage", "damage_equivalent_load"]
            parts.append(lt[names].assign_attrs(lt.attrs))
        results = xr.concat(parts, dim="heading", data_vars="all", combine_attrs="override")
        results = results.assign_coords(heading=("heading", scenario.headings, {"units": "deg"}))
        results["stress_per_load"] = lt.stress_per_load
        kind = (
            f"spectral ({detail.method}) fatigue of the linear model in the scenario's sea "
            f"(hs {hs:g} m, tp {tp:g} s), as if it lasted all year"
        )
        text = scenario.text
    keep = ("sn_curve", "fatigue_method", "thickness_mm", "reference_cycles", "del_slope",
            "design_life_years", "design_fatigue_factor", "record_s")  # fmt: skip
    results.attrs = {k: v for k, v in results.attrs.items() if k in keep} | {
        "fatigue_from": kind,
        "input": str(given),
        **provenance(),
        "scenario": text,
    }
    write_netcdf(results, output)
    print(kind)
    print("\n".join(_fatigue_lines(results)))
    print(f"wrote {output}")
    return 0


def _schema(args: argparse.Namespace) -> int:
    from .schema import scenario_reference

    text = scenario_reference()
    if args.output is None:
        print(text, end="")
        return 0
    write_atomically(check_file_target(args.output), lambda path: path.write_text(text))
    print(f"wrote {args.output}")
    return 0


def _example(args: argparse.Namespace) -> int:
    from . import builtin_scenarios

    if args.name == "list":
        for name in builtin_scenarios.names():
            print(f"{name:>12}  {builtin_scenarios.title_of(name)}")
        print("run one with `vlfs run builtin:NAME`; write it out with `vlfs example NAME -o FILE`")
        return 0
    source = builtin_scenarios.path_of(args.name)
    output = check_file_target(args.output or f"{args.name}.toml")
    if output.exists():
        raise VlfsError(f"{output}: exists; remove it or give another -o")
    write_atomically(output, lambda path: path.write_text(source.read_text()))
    print(f"wrote {output} (run it with `vlfs run {output}`)")
    return 0


def _demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    if args.modules < 2:
        raise VlfsError("--modules must be at least 2")
    path = run_demo(check_folder_target(args.output), n_modules=args.modules)
    with xr.open_dataset(path, engine="h5netcdf") as data:
        print(f"wrote {path} and {path.with_suffix('.png')}")
        print("peak |connector force| (MN) per joint:")
        for scheme in data.scheme.values:
            peaks = np.abs(data.connector_force.sel(scheme=scheme)).max("time") / 1e6
            print(f"  {scheme:>18}: " + "  ".join(f"{p:8.2f}" for p in peaks.values))
    return 0


def _add_fatigue_options(
    command: argparse.ArgumentParser, stress_needed: str, *, spectral: bool = True
) -> None:
    """The options of the ``[fatigue]`` keys, each replacing the table's; the table
    comes from ``--fatigue FILE`` or the input's scenario (``vlfs schema``).
    ``--method`` (the spectral stress-range distribution) only where the command
    computes spectral fatigue (``spectral``)."""
    group = command.add_argument_group(
        "fatigue",
        "the connectors' fatigue detail: the input's [fatigue] table (or --fatigue "
        "FILE's), each option replacing its key (see `vlfs schema`)",
    )
    group.add_argument(
        "--fatigue", type=Path, metavar="FILE", help="a TOML file with a [fatigue] table"
    )
    group.add_argument(
        "--stress-per-load",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        help=f"stress per unit load in x, y, z for every connector, Pa/N ({stress_needed})",
    )
    group.add_argument(
        "--stress-concentration", type=float, metavar="K", help="SCF multiplying it (default: 1)"
    )
    group.add_argument("--curve", help="DNV-RP-C203 S-N curve (default: D)")
    group.add_argument(
        "--environment",
        choices=["air", "seawater-cp"],
        help="the S-N curve's environment (default: seawater-cp)",
    )
    if spectral:
        group.add_argument(
            "--method",
            choices=["dirlik", "narrow-band"],
            help="stress-range distribution of spectral fatigue (default: dirlik)",
        )
    group.add_argument("--thickness", type=float, help="mm, for the thickness correction")
    group.add_argument(
        "--reference-cycles",
        type=float,
        metavar="N",
        help="cycles of the damage-equivalent loads (default: 1e7)",
    )
    group.add_argument(
        "--del-slope",
        type=float,
        metavar="M",
        help="inverse slope of the damage-equivalent loads (default: the curve's m1)",
    )
    group.add_argument(
        "--design-life", type=float, metavar="YEARS", help="design life, years (default: 25)"
    )
    group.add_argument(
        "--design-fatigue-factor",
        type=float,
        metavar="DFF",
        help="the design damage's factor on the design life's damage (default: 1)",
    )


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(
        prog="vlfs",
        description="Connector loads of very large floating structures in waves and collisions.",
    )
    top.add_argument("--version", action="version", version=f"vlfs {__version__}")
    commands = top.add_subparsers(dest="command", required=True)

    run = commands.add_parser(
        "run", help="simulate a scenario (every heading, with and without impacts)"
    )
    run.add_argument(
        "scenario",
        type=Path,
        help="scenario TOML file (see `vlfs schema`), or builtin:NAME (vlfs example list)",
    )
    run.add_argument(
        "-o", "--output", type=Path, help="results NetCDF (default: SCENARIO.nc, here)"
    )
    run.add_argument(
        "--plot", type=Path, metavar="DIR", help="also write the figures into DIR (default: none)"
    )
    run.set_defaults(handler=_run)

    mc = commands.add_parser("montecarlo", help="many seeds of a scenario's sea: load statistics")
    mc.add_argument("scenario", type=Path, help="scenario TOML file; every heading is a campaign")
    mc.add_argument("--seeds", type=int, required=True, help="number of seeds (>= 1)")
    mc.add_argument(
        "--duration", type=float, help="record length per seed, s (default: [time] duration)"
    )
    mc.add_argument(
        "--scheduler", help="Dask scheduler address, tcp://host:port (default: run here)"
    )
    mc.add_argument(
        "-o", "--output", type=Path, help="campaign NetCDF (default: SCENARIO.campaign.nc, here)"
    )
    mc.add_argument(
        "--store", type=Path, help="checkpoint folder, reused on restart (default: OUTPUT.store)"
    )
    mc.add_argument("--batch", type=int, help="seeds per chunk (default: 16)")
    mc.add_argument("--threads", type=int, help="threads per chunk (default: all cores)")
    mc.add_argument(
        "--peaks", type=int, default=0, help="keep each seed's K largest cycle peaks (default: 0)"
    )
    _add_fatigue_options(
        mc,
        "counts each seed's rainflow fatigue when given or in a [fatigue] table",
        spectral=False,
    )
    mc.add_argument(
        "--hysteresis",
        type=float,
        default=0.0,
        metavar="N",
        help="with fatigue, drop the turning points the load retreats from by at most N "
        "newtons: the rainflow cycles of range at most N go, a lossy filter "
        "(default: 0, lossless)",
    )
    mc.set_defaults(handler=_montecarlo)

    extremes = commands.add_parser("extremes", help="extreme-value fit of a campaign's maxima")
    extremes.add_argument("campaign", type=Path, help="a vlfs montecarlo NetCDF file")
    extremes.add_argument("--connector", required=True, help="the connector's name")
    extremes.add_argument(
        "--direction", default="x", choices=["x", "y", "z"], help="load direction (default: x)"
    )
    extremes.add_argument(
        "--law", default="gumbel", choices=["gumbel", "gev"], help="law fitted (default: gumbel)"
    )
    extremes.add_argument(
        "--records",
        type=float,
        default=100.0,
        help="return period, in records (storms), >= 1 (default: 100)",
    )
    extremes.add_argument(
        "--resamples",
        type=int,
        default=500,
        help="bootstrap refits for the return level's interval (default: 500)",
    )
    extremes.add_argument(
        "-o", "--output", type=Path, default=Path("."), help="folder for the plots (default: .)"
    )
    extremes.set_defaults(handler=_extremes)

    plot = commands.add_parser(
        "plot",
        help="figures of connector loads from a results file, or of several side by side",
    )
    plot.add_argument(
        "results",
        type=Path,
        nargs="+",
        help="a results file of `vlfs run`; with two or more, their loads overlaid, "
        "each labelled by its file name",
    )
    plot.add_argument(
        "--case",
        choices=["waves", "waves+impact"],
        help="the case compared (default: waves+impact where every file has it)",
    )
    plot.add_argument(
        "-o", "--output", type=Path, default=Path("."), help="folder for the PNGs (default: .)"
    )
    plot.add_argument(
        "--connector",
        action="append",
        help="connector to plot (repeatable; default: the first two)",
    )
    plot.set_defaults(handler=_plot)

    rao = commands.add_parser("rao", help="frequency-domain connector-force RAOs of a scenario")
    rao.add_argument("scenario", type=Path, help="scenario TOML file; every heading")
    rao.add_argument(
        "--omega-min", type=float, default=0.2, help="lowest frequency, rad/s (default: 0.2)"
    )
    rao.add_argument(
        "--omega-max", type=float, default=1.5, help="highest frequency, rad/s (default: 1.5)"
    )
    rao.add_argument("--count", type=int, default=14, help="number of frequencies (default: 14)")
    rao.add_argument(
        "-o",
        "--output",
        type=Path,
        help="NetCDF of the complex RAOs as magnitude and phase (default: SCENARIO.rao.nc, here)",
    )
    rao.set_defaults(handler=_rao)

    spectral = commands.add_parser(
        "spectral",
        help="response spectra and spectral statistics of the connector loads (linear model)",
    )
    spectral.add_argument("scenario", type=Path, help="scenario TOML file; every heading")
    spectral.add_argument(
        "--duration",
        type=float,
        help="duration of the maxima, s (default: the scenario's [time] duration)",
    )
    spectral.add_argument(
        "-o",
        "--output",
        type=Path,
        help="NetCDF of the spectra and statistics (default: SCENARIO.spectral.nc, here)",
    )
    spectral.set_defaults(handler=_spectral)

    lt = commands.add_parser(
        "longterm",
        help="long-term loads and fatigue of the connectors over a wave scatter diagram",
    )
    lt.add_argument("scenario", type=Path, help="scenario TOML file (its sea: spectrum, gamma)")
    lt.add_argument(
        "--site", type=Path, help="TOML file with a [site] table (default: the scenario's [site])"
    )
    lt.add_argument(
        "--years",
        type=float,
        nargs="+",
        default=[1.0, 10.0, 100.0],
        help="return periods, years (default: 1 10 100)",
    )
    lt.add_argument(
        "--law",
        choices=["rayleigh", "rice"],
        help="short-term law of the maxima of spectral cells (default: rayleigh)",
    )
    _add_fatigue_options(lt, "computes the fatigue when given or in a [fatigue] table")
    lt.add_argument(
        "--analysis",
        default="auto",
        choices=["auto", "spectral", "time-domain"],
        help="the cells' statistics: spectral (the linear model), a campaign a cell "
        "(time-domain), or auto: the time domain where the model is nonlinear (default)",
    )
    lt.add_argument("--seeds", type=int, help="seeds of each time-domain cell (>= 5; default: 20)")
    lt.add_argument(
        "--duration",
        type=float,
        help="record of each time-domain seed, s, the ramp included (default: ramp + 3 h)",
    )
    lt.add_argument(
        "--hysteresis",
        type=float,
        default=0.0,
        metavar="N",
        help="time-domain fatigue: drop the turning points the load retreats from by at "
        "most N newtons (the cycles of range at most N go, a lossy filter) "
        "(default: 0, lossless)",
    )
    lt.add_argument(
        "--threads",
        type=int,
        help="cells at once, or each time-domain cell's threads (default: all cores)",
    )
    lt.add_argument(
        "--scheduler", help="Dask scheduler address, tcp://host:port (default: run here)"
    )
    lt.add_argument(
        "--store", type=Path, help="folder of finished cells, reused on restart (default: none)"
    )
    lt.add_argument(
        "-o",
        "--output",
        type=Path,
        help="results NetCDF (default: SCENARIO.longterm.nc, here); the figures go next to it",
    )
    lt.set_defaults(handler=_longterm)

    fat = commands.add_parser(
        "fatigue",
        help="connector fatigue: damage, life and damage-equivalent loads per connector "
        "and direction",
    )
    fat.add_argument(
        "input",
        type=Path,
        help="a `vlfs run` results file (.nc: rainflow of its histories after the ramp), "
        "or a scenario (spectral fatigue of the linear model in its sea, each heading)",
    )
    _add_fatigue_options(fat, "needed without a [fatigue] table")
    fat.add_argument("--threads", type=int, help="threads of a scenario's statistics")
    fat.add_argument(
        "-o", "--output", type=Path, help="results NetCDF (default: INPUT.fatigue.nc, here)"
    )
    fat.set_defaults(handler=_fatigue)

    example = commands.add_parser(
        "example", help="the scenarios shipped with vlfs: list them, or write one out"
    )
    example.add_argument("name", help="`list`, or a shipped scenario's name (e.g. paper)")
    example.add_argument(
        "-o", "--output", type=Path, help="the file to write (default: NAME.toml, here)"
    )
    example.set_defaults(handler=_example)

    schema = commands.add_parser(
        "schema", help="the scenario-file key reference (Markdown): tables, keys, defaults, units"
    )
    schema.add_argument("-o", "--output", type=Path, help="write it to this file (default: print)")
    schema.set_defaults(handler=_schema)

    commands.add_parser(
        "bem",
        help="compute a database with Capytaine (vlfs[bem]); "
        "arguments go to python -m vlfs.hydro.bem",
        add_help=False,
    )

    demo = commands.add_parser("demo", help="engine demonstration (heaving chain, pulse)")
    demo.add_argument(
        "-o",
        "--output",
        type=Path,
        default=Path("results"),
        help="folder for demo.nc and demo.png (default: results)",
    )
    demo.add_argument("--modules", type=int, default=5, help="number of modules, >= 2 (default: 5)")
    demo.set_defaults(handler=_demo)
    return top


def show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """Prints a warning as one line, ``vlfs: warning: ...``, without the source line
    that raised it (the messages name the file, table and key concerned)."""
    print(f"vlfs: warning: {message}", file=sys.stderr if file is None else file)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["bem"]:  # its own options, --help included, go to its parser
        from .hydro import bem

        return int(bem.main(argv[1:]))
    args = parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = show_warning
            return int(args.handler(args))
    except VlfsError as err:
        print(f"vlfs: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("vlfs: interrupted", file=sys.stderr)
        return 130
