"""Figures like the paper's Fig. 5-16: connector loads in x, y, z, waves only and
waves plus impact overlaid, one figure per heading."""

from __future__ import annotations

from pathlib import Path

import xarray as xr


def plot_connector_loads(
    data: xr.Dataset, folder: Path, connectors: list[str] | None = None
) -> list[Path]:
    """Connector-load figures, one PNG per heading.

    Each figure has a row per connector and a column per direction (x, y, z),
    waves only and waves plus impact overlaid.

    Parameters
    ----------
    data : xarray.Dataset
        Results of :func:`vlfs.study.run_study` (or a file ``vlfs run`` wrote).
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
                ax.set_title(f"{name} {direction}, heading {heading:g} deg", fontsize=10)
                ax.set_ylabel("load (MN)")
                ax.grid(alpha=0.3)
        for ax in axes[-1]:
            ax.set_xlabel("time (s)")
        axes[0, 0].legend(fontsize=8)
        path = folder / f"connector_loads_heading_{heading:g}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
