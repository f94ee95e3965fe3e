"""``vlfs bem`` and ``python -m vlfs.hydro.bem``: a database computed with Capytaine, to NetCDF."""

from __future__ import annotations

import argparse
import logging
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import InputError
from ._capytaine import BEMError
from .buoyancy import RHO, G
from .compute import compute_hydrodynamics
from .geometry import ARRAY_SPACING, paper_array_body, paper_module_body
from .symmetry import symmetrized

#: The logger of the whole package, whose INFO messages the command shows.
LOG = logging.getLogger(__package__)


def parse_grid(text: str, what: str) -> np.ndarray:
    """A grid of values from the command line.

    Parameters
    ----------
    text : str
        ``"start:stop:step"`` (stop included) or a comma-separated list.
    what : str
        The option's name, for messages.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    InputError
        When ``text`` is neither form, or the step is not positive.
    """
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if step <= 0:
                raise ValueError("step must be positive")
            count = int(math.floor((stop - start) / step + 1e-9)) + 1
            return np.round(start + step * np.arange(count), 10)
        return np.array([float(v) for v in text.split(",") if v.strip()])
    except ValueError as error:
        raise InputError(
            f"--{what}: expected 'start:stop:step' or a comma-separated list, got {text!r} "
            f"({error})"
        ) from error


def build_parser() -> argparse.ArgumentParser:
    """The command's argument parser.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = argparse.ArgumentParser(
        prog="python -m vlfs.hydro.bem",
        description="Hydrodynamic database of the paper's semi-submersible module (or of an "
        "array of them, or of any mesh file) with Capytaine, written with HydroDB.to_netcdf.",
    )
    parser.add_argument("--output", required=True, type=Path, help="NetCDF file to write")
    parser.add_argument(
        "--resolution",
        type=float,
        default=2.5,
        help="nominal panel size of the module's mesh in metres (default 2.5: "
        "10,000 hull + 1,024 lid panels)",
    )
    parser.add_argument(
        "--omegas",
        default="0.05:2.5:0.05",
        help="wave frequencies in rad/s, 'start:stop:step' or a list (default "
        "0.05:2.5:0.05); infinite (and zero) frequency are always added",
    )
    parser.add_argument(
        "--headings", default="0:345:15", help="headings in degrees (default 0:345:15)"
    )
    parser.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="folder for per-frequency results; a killed run resumes from it",
    )
    parser.add_argument(
        "--modules",
        type=int,
        default=1,
        help="number of modules end to end with hydrodynamic interaction (default 1; "
        "the paper's array is 5)",
    )
    parser.add_argument(
        "--spacing",
        type=float,
        default=ARRAY_SPACING,
        help="distance between module centres in metres (default 300)",
    )
    parser.add_argument(
        "--mesh",
        type=Path,
        default=None,
        help="any mesh file Capytaine reads, instead of the paper's module",
    )
    parser.add_argument(
        "--center-of-mass",
        type=float,
        nargs=3,
        default=None,
        metavar=("X", "Y", "Z"),
        help="with --mesh: centre of mass, for the weight terms of the stiffness",
    )
    parser.add_argument("--mass", type=float, default=None, help="with --mesh: mass in kg")
    parser.add_argument(
        "--water-depth", type=float, default=np.inf, help="metres (default inf: deep water)"
    )
    parser.add_argument("--rho", type=float, default=RHO, help="water density (default 1025)")
    parser.add_argument("--g", type=float, default=G, help="gravity (default 9.81)")
    parser.add_argument("--method", choices=("direct", "indirect"), default="direct")
    parser.add_argument("--n-threads", type=int, default=None, help="BLAS/OpenMP threads")
    parser.add_argument(
        "--no-zero-frequency", action="store_true", help="skip the omega = 0 radiation"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--no-symmetrize",
        action="store_true",
        help="keep A and B as solved (default: replace them by (A + A^T)/2)",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Computes a database with Capytaine and writes it (``--output FILE ...``).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``); ``--help`` lists them.

    Returns
    -------
    int
        0 on success, 2 on an input error, a BEM failure or a missing Capytaine
        (the message on stderr).
    """
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    LOG.setLevel(logging.INFO)
    try:
        omegas = parse_grid(args.omegas, "omegas")
        headings = parse_grid(args.headings, "headings")
        started = time.perf_counter()
        if args.mesh is not None:
            body: Any = args.mesh
        elif args.modules == 1:
            body = paper_module_body(args.resolution)
        else:
            body = paper_array_body(args.resolution, n_modules=args.modules, spacing=args.spacing)
        db = compute_hydrodynamics(
            body,
            omegas,
            headings,
            rho=args.rho,
            g=args.g,
            water_depth=args.water_depth,
            cache=args.cache,
            progress=not args.no_progress,
            method=args.method,
            n_threads=args.n_threads,
            zero_frequency=not args.no_zero_frequency,
            center_of_mass=args.center_of_mass,
            mass=args.mass,
        )
        if not args.no_symmetrize:
            db, asymmetry = symmetrized(db)
            LOG.info(
                "symmetrized A, B, A_inf, A_0; largest asymmetry removed, relative to "
                "sqrt(M_ii M_jj): %s",
                ", ".join(f"{name} {value:.2e}" for name, value in asymmetry.items()),
            )
        args.output.parent.mkdir(parents=True, exist_ok=True)
        db.to_netcdf(args.output)
    except (InputError, BEMError, ImportError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    attrs = db.dataset.attrs
    print(db)
    if attrs.get("hydrostatics_report"):
        print(attrs["hydrostatics_report"])
    print(
        f"wrote {args.output} ({args.output.stat().st_size / 1e6:.2f} MB) in "
        f"{time.perf_counter() - started:.0f} s "
        f"({attrs['n_frequencies_solved_now']} frequencies solved now, "
        f"{attrs['n_hull_panels']} hull + {attrs['n_lid_panels']} lid panels, Capytaine "
        f"{attrs['capytaine_version']})"
    )
    return 0
