"""A scenario's load cases: every heading, with and without its impacts, in one dataset
(what ``vlfs run`` computes)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .provenance import provenance
from .scenario import Scenario
from .simulate import simulate

CASES = ("waves", "waves+impact")


def run_load_cases(scenario: Scenario, *, progress: bool | None = None) -> xr.Dataset:
    """Simulates each heading of ``scenario`` with waves only and, if it has
    impacts or ships, with waves and them. Dimensions ``heading`` (deg) and ``case``
    are added to :func:`vlfs.simulate`'s variables.

    Parameters
    ----------
    scenario : Scenario
        The scenario, with one or more headings.
    progress : bool, optional
        A progress bar of the time steps with ETA; default: on when stderr is a
        terminal.
    """
    from tqdm.auto import tqdm

    collides = bool(scenario.impacts or scenario.ships)
    cases = CASES if collides else CASES[:1]
    steps = round(scenario.time.duration / scenario.time.dt)
    disabled = None if progress is None else not progress
    per_heading = []
    with tqdm(
        total=steps * len(cases) * len(scenario.headings),
        unit="step",
        unit_scale=True,
        disable=disabled,
        desc="time steps",
        leave=False,
    ) as bar:
        for heading in scenario.headings:
            one = scenario.with_heading(heading)
            bar.set_description(f"heading {heading:g} deg")
            runs = [simulate(one.without_impacts(), progress=bar.update)]
            if collides:
                runs.append(simulate(one, progress=bar.update))
            # The impacts' and ships' variables are the waves+impact case's alone.
            alone = [
                str(v)
                for v in runs[-1].data_vars
                if v == "impact_force" or str(v).startswith("ship_")
            ]
            kept = {name: runs[-1][name] for name in alone}
            merged = xr.concat(
                [r.drop_vars([*alone, "impact", "ship"], errors="ignore") for r in runs],
                dim="case",
            )
            merged = merged.assign(kept)
            per_heading.append(merged.assign_coords(case=list(cases)))
    data = xr.concat(per_heading, dim="heading", combine_attrs="drop_conflicts")
    data = data.assign_coords(heading=("heading", scenario.headings, {"units": "deg"}))
    data.attrs.pop("heading_deg", None)
    data.attrs.update(provenance())  # the cases' creation times differ: the whole's
    return data


def after_ramp(data: xr.Dataset) -> xr.Dataset:
    """Results (of :func:`run_load_cases` or :func:`vlfs.simulate`) from the first
    sample at or after the start-up ramp (``ramp_s``), as :func:`vlfs.montecarlo`
    takes its statistics."""
    dt, ramp = float(data.attrs["dt_s"]), float(data.attrs["ramp_s"])
    start = min(np.ceil(ramp / dt) * dt, float(data.time[-1]))
    return data.sel(time=data.time >= start - 0.5 * dt)


def summary_table(data: xr.Dataset) -> str:
    """Max, min and standard deviation (MN) of each connector's load per direction,
    over the record after the start-up ramp (:func:`after_ramp`)."""
    ramp = float(data.attrs["ramp_s"])
    force = after_ramp(data).connector_force / 1e6
    lines = [
        f"connector loads from t = {float(force.time[0]):g} s (after the {ramp:g} s ramp)",
        f"{'heading':>7} {'case':>12} {'conn':>5} {'dir':>3} "
        f"{'max MN':>9} {'min MN':>9} {'std MN':>9}",
    ]
    for heading in data.heading.values:
        for case in data.case.values:
            for connector in data.connector.values:
                for direction in data.direction.values:
                    f = force.sel(
                        heading=heading, case=case, connector=connector, direction=direction
                    ).values
                    lines.append(
                        f"{heading:7.1f} {case:>12} {connector:>5} {direction:>3} "
                        f"{np.max(f):9.3f} {np.min(f):9.3f} {np.std(f):9.3f}"
                    )
    return "\n".join(lines)


def ship_table(data: xr.Dataset) -> str:
    """Each ``[[ship]]``'s collision by heading, from its statistics
    (:data:`vlfs.simulate.SHIP_STATISTICS`): its peak force (MN), the first and last
    samples its bow carried force (s; "on" where it was still in contact at the
    record's end), the impulse it gives (MN s), the energy its bow's crushing absorbs
    (MJ) and its speed along its course after (m/s); empty without ships."""
    if "ship_force" not in data:
        return ""
    lines = [
        "ship collisions by contact",
        f"{'heading':>7} {'ship':>14} {'peak MN':>9} {'contact s':>15} {'impulse MN s':>13} "
        f"{'crushing MJ':>12} {'speed after m/s':>16}",
    ]
    for heading in data.heading.values:
        for ship in data.ship.values:
            one = data.sel(heading=heading, ship=ship)
            start, end = float(one.ship_contact_start), float(one.ship_contact_end)
            until = "on" if np.isnan(end) else f"{end:.2f}"
            contact = "none" if np.isnan(start) else f"{start:.2f}-{until}"
            lines.append(
                f"{heading:7.1f} {ship:>14} {float(one.ship_peak_force) / 1e6:9.3f} "
                f"{contact:>15} {float(one.ship_impulse) / 1e6:13.1f} "
                f"{float(one.ship_crushing_energy) / 1e6:12.1f} "
                f"{float(one.ship_final_velocity):16.3f}"
            )
    return "\n".join(lines)


def campaign_ship_table(data: xr.Dataset) -> str:
    """Each ``[[ship]]``'s collisions over a campaign's seeds (``vlfs montecarlo``'s
    dataset, dims ``heading``, ``seed``, ``ship``), by heading: the least, mean and
    largest over the seeds of its peak force (MN), deepest indentation (m), crushing
    energy (MJ), first contact and contact duration (s) and speed after (m/s), and
    how many seeds it touched in; empty without ships."""
    if "ship_peak_force" not in data:
        return ""
    columns = [
        ("peak MN", "ship_peak_force", 1e-6, ".3f"),
        ("indentation m", "ship_max_indentation", 1.0, ".3f"),
        ("crushing MJ", "ship_crushing_energy", 1e-6, ".1f"),
        ("contact s", "ship_contact_start", 1.0, ".2f"),
        ("duration s", "ship_contact_duration", 1.0, ".2f"),
        ("speed after m/s", "ship_final_velocity", 1.0, ".3f"),
    ]
    header = f"{'heading':>7} {'ship':>14} {'over seeds':>10} {'touched':>7} " + " ".join(
        f"{title:>{max(len(title), 9)}}" for title, *_ in columns
    )
    lines = ["ship collisions by contact (waves+impact)", header]
    for heading in data.heading.values:
        for ship in data.ship.values:
            one = data.sel(heading=heading, ship=ship)
            touched = int(np.sum(~np.isnan(one.ship_contact_start.values)))
            for label, reduce in (("min", np.nanmin), ("mean", np.nanmean), ("max", np.nanmax)):
                cells = []
                for title, name, scale, form in columns:
                    values = one[name].values * scale
                    value = reduce(values) if np.any(~np.isnan(values)) else np.nan
                    text = "-" if np.isnan(value) else format(value, form)
                    cells.append(f"{text:>{max(len(title), 9)}}")
                lines.append(
                    f"{heading:7.1f} {ship:>14} {label:>10} "
                    f"{touched:>3}/{one.seed.size:<3} " + " ".join(cells)
                )
    return "\n".join(lines)
