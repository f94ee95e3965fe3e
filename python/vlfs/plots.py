"""Figures like the paper's Fig. 5-16: connector loads in x, y, z, waves only and
waves plus impact overlaid, one figure per heading."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr


def impact_windows(data: xr.Dataset) -> list[tuple[float, float]]:
    """The time spans (s) in which an impact of ``data`` pushes (``impact_force``)."""
    if "impact_force" not in data or data.sizes.get("impact", 0) == 0:
        return []
    force = data.impact_force
    pushing = (abs(force) > 0).any(dim=[d for d in force.dims if d != "time"]).values
    time = data.time.values
    edges = np.flatnonzero(np.diff(np.concatenate([[0], pushing.astype(int), [0]])))
    return [
        (float(time[a]), float(time[min(b, time.size - 1)]))
        for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]


def plot_connector_loads(
    data: xr.Dataset, folder: Path, connectors: list[str] | None = None
) -> list[Path]:
    """Connector-load figures, one PNG per heading.

    Each figure has a row per connector and a column per direction (x, y, z),
    waves only and waves plus impact overlaid, the impacts' time shaded, and a
    title with the scenario's title and the heading.

    Parameters
    ----------
    data : xarray.Dataset
        Results of :func:`vlfs.load_cases.run_load_cases` (or a file ``vlfs run`` wrote).
    folder : path
        Where to write the figures (created if needed).
    connectors : list of str, optional
        The connectors to plot; default the first two (the paper's C1 and C2).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    names = connectors or [str(c) for c in data.connector.values[:2]]
    written = []
    for heading in data.heading.values:
        fig, axes = plt.subplots(
            len(names),
            3,
            figsize=(13, 3.2 * len(names)),
            sharex=True,
            squeeze=False,
            layout="constrained",
        )
        for row, name in enumerate(names):
            for col, direction in enumerate(data.direction.values):
                ax = axes[row, col]
                # Waves plus impact first, waves only drawn over it.
                for case, colour in zip(
                    data.case.values[::-1], ("tab:red", "tab:blue"), strict=False
                ):
                    f = data.connector_force.sel(
                        heading=heading, case=case, connector=name, direction=direction
                    )
                    ax.plot(data.time, f / 1e6, color=colour, lw=0.7, label=str(case))
                for start, end in impact_windows(data):
                    ax.axvspan(start, end, color="0.85", zorder=0, label="impact")
                ax.set_title(f"{name} {direction}", fontsize=10)
                ax.set_ylabel("load (MN)")
                ax.grid(alpha=0.3)
        for ax in axes[-1]:
            ax.set_xlabel("time (s)")
        handles, labels = axes[0, 0].get_legend_handles_labels()
        unique = dict(zip(labels, handles, strict=True))
        axes[0, 0].legend(unique.values(), unique.keys(), fontsize=8)
        title = data.attrs.get("title") or "connector loads"
        fig.suptitle(f"{title}: connector loads (MN), heading {heading:g} deg", fontsize=11)
        path = folder / f"connector_loads_heading_{heading:g}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
