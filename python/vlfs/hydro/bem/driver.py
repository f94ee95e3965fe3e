"""The Capytaine driver: every problem of one frequency at a time, checked, in bounded memory.

Capytaine 3.0 keeps about 1.8 GB of influence matrices and LU factors per solved
frequency on an 8,000-panel mesh, so a run of 40 or more frequencies would exhaust
a 24 GB machine: :class:`FrequencySolver` drops them after each frequency. Some
failures (e.g. ``n_threads`` without ``threadpoolctl``) come back as NaN without an
exception, so every force is checked to be finite.
"""

from __future__ import annotations

import gc
import logging
import sys
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from ..database import DOF_DIMS
from ._capytaine import BEMError, import_capytaine
from .bodies import dof_names
from .cache import FrequencyCache, frequency_label

LOG = logging.getLogger(__name__)

#: Capytaine's warning at omega = 0 or inf, where its symbolic factors are cast to float.
_CASTING = "Casting complex values to real"


class FrequencySolver:
    """Solves every problem of one frequency and then clears Capytaine's caches.

    Parameters
    ----------
    body : capytaine.FloatingBody or capytaine.Multibody
        A body or an array of bodies.
    rho : float
        Water density, kg/m^3.
    g : float
        Acceleration of gravity, m/s^2.
    water_depth : float
        Water depth, m; ``inf`` for deep water.
    wave_directions : numpy.ndarray
        Headings of the diffraction problems, rad.
    method : str
        ``"direct"`` or ``"indirect"`` (Capytaine's ``BEMSolver`` method).
    n_threads : int or None
        Threads of each solve (None: Capytaine's default).
    """

    def __init__(
        self,
        body: Any,
        *,
        rho: float,
        g: float,
        water_depth: float,
        wave_directions: np.ndarray,
        method: str,
        n_threads: int | None,
    ) -> None:
        cpt = import_capytaine()
        self.cpt = cpt
        self.body = body
        self.rho, self.g, self.water_depth = float(rho), float(g), float(water_depth)
        self.wave_directions = np.asarray(wave_directions, dtype=float)
        self.dofs = dof_names(body)
        self.n_threads = n_threads
        self.solver = cpt.BEMSolver(method=method)

    def clear(self) -> None:
        """Drops the engine's cached influence matrices and LU factors (a few GB)."""
        engine = self.solver.engine
        for attribute in ("last_computed_matrices", "last_computed_inputs"):
            if hasattr(engine, attribute):
                setattr(engine, attribute, None)
        # Capytaine 3.0 also keeps every NestedBlockCirculantMatrix converted for the
        # LU solve in a class-level functools.lru_cache (maxsize 128): about 1.8 GB
        # per frequency at 8,500 panels, never released. Empty those caches too.
        try:
            from capytaine.tools import block_circulant_matrices as circulant
        except ImportError:  # other versions
            circulant = None
        if circulant is not None:
            for value in vars(circulant).values():
                if isinstance(value, type):
                    for member in vars(value).values():
                        if hasattr(member, "cache_clear"):
                            member.cache_clear()
        gc.collect()

    def _solve_problem(self, problem: Any, what: str, omega: float) -> Any:
        """One Capytaine solve.

        Parameters
        ----------
        problem : capytaine.RadiationProblem or capytaine.DiffractionProblem
            The problem to solve.
        what : str
            The problem, for messages.
        omega : float
            Frequency, rad/s.

        Returns
        -------
        capytaine result

        Raises
        ------
        BEMError
            When Capytaine fails, naming the frequency and the problem.
        """
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message=_CASTING)
                return self.solver.solve(
                    problem, keep_details=False, n_threads=self.n_threads, _check_wavelength=False
                )
        except Exception as error:  # noqa: BLE001 - re-raised with the frequency and problem
            self.clear()
            raise BEMError(
                f"Capytaine failed at omega = {frequency_label(omega)} rad/s, {what}: {error}"
            ) from error

    def _finite(self, values: Sequence[Any], what: str, omega: float) -> np.ndarray:
        """``values`` (one per DOF) as an array, checked to be finite.

        Parameters
        ----------
        values : sequence
            One value per DOF of :attr:`dofs`.
        what : str
            The problem, for messages.
        omega : float
            Frequency, rad/s.

        Returns
        -------
        numpy.ndarray

        Raises
        ------
        BEMError
            Naming the frequency, the problem and the DOFs when one is not finite.
        """
        array = np.asarray(values)
        if not np.all(np.isfinite(array)):
            self.clear()
            bad = sorted({self.dofs[i] for i in np.argwhere(~np.isfinite(array))[:, 0]})
            raise BEMError(
                f"non-finite result at omega = {frequency_label(omega)} rad/s, {what} "
                f"(DOFs {bad}); check the mesh"
            )
        return array

    def solve(self, omega: float) -> xr.Dataset:
        """Radiation of every DOF and, at finite non-zero omega, diffraction at every heading.

        Parameters
        ----------
        omega : float
            Frequency, rad/s; ``0`` and ``inf`` solve the radiation problems only.

        Returns
        -------
        xarray.Dataset
            In Capytaine's convention (``exp(-i w t)``): ``added_mass`` and
            ``damping`` (influenced_dof, radiating_dof), and ``diffraction`` and
            ``froude_krylov`` (direction, influenced_dof, complex), per metre of
            wave amplitude; attrs ``omega``, ``phase`` and ``dofs``.

        Raises
        ------
        BEMError
            When a solve fails or a value is not finite.
        """
        from capytaine.bem.airy_waves import froude_krylov_force

        cpt = self.cpt
        n = len(self.dofs)
        added = np.zeros((n, n))
        damping = np.zeros((n, n))
        common = dict(
            body=self.body, rho=self.rho, g=self.g, water_depth=self.water_depth, omega=omega
        )
        for j, dof in enumerate(self.dofs):
            what = f"radiation of {dof}"
            result = self._solve_problem(
                cpt.RadiationProblem(radiating_dof=dof, **common), what, omega
            )
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message=_CASTING)
                added[:, j] = self._finite([result.added_mass[d] for d in self.dofs], what, omega)
                damping[:, j] = self._finite(
                    [result.radiation_damping[d] for d in self.dofs], what, omega
                )
        regular = 0.0 < omega < np.inf
        n_directions = self.wave_directions.size if regular else 0
        diffraction = np.zeros((n_directions, n), dtype=complex)
        froude_krylov = np.zeros((n_directions, n), dtype=complex)
        for k in range(n_directions):
            beta = float(self.wave_directions[k])
            problem = cpt.DiffractionProblem(wave_direction=beta, **common)
            what = f"diffraction at heading {np.degrees(beta):g} deg"
            result = self._solve_problem(problem, what, omega)
            diffraction[k] = self._finite([result.forces[d] for d in self.dofs], what, omega)
            fk = froude_krylov_force(problem)
            froude_krylov[k] = self._finite(
                [fk[d] for d in self.dofs], f"Froude-Krylov force, {what}", omega
            )
        self.clear()
        influenced = DOF_DIMS[0]
        return xr.Dataset(
            {
                "added_mass": (DOF_DIMS, added),
                "damping": (DOF_DIMS, damping),
                "diffraction": (("direction", influenced, "complex"), _split(diffraction)),
                "froude_krylov": (("direction", influenced, "complex"), _split(froude_krylov)),
            },
            coords={"direction": self.wave_directions[:n_directions], "complex": ["re", "im"]},
            attrs={
                "omega": float(omega),
                "phase": "capytaine exp(-i omega t)",
                "dofs": list(self.dofs),
            },
        )


def _split(values: np.ndarray) -> np.ndarray:
    """Complex values as a last axis of (real, imaginary) parts, for NetCDF.

    Parameters
    ----------
    values : numpy.ndarray
        Complex.

    Returns
    -------
    numpy.ndarray
        Real, with a last axis of length 2.
    """
    return np.stack([values.real, values.imag], axis=-1)


@dataclass(frozen=True)
class SolvedFrequencies:
    """What :func:`solve_frequencies` returns.

    Attributes
    ----------
    results : dict of float to xarray.Dataset
        :meth:`FrequencySolver.solve`'s result of each frequency (rad/s).
    n_solved : int
        The frequencies solved in this call (the others came from the cache).
    elapsed : float
        Wall-clock time of the call, s.
    """

    results: dict[float, xr.Dataset]
    n_solved: int
    elapsed: float


def solve_frequencies(
    solver: FrequencySolver,
    omegas: Sequence[float],
    *,
    cache: FrequencyCache | None = None,
    progress: bool = True,
) -> SolvedFrequencies:
    """Solves the frequencies one after the other, taking those already in the cache.

    Parameters
    ----------
    solver : FrequencySolver
        The solver of one frequency.
    omegas : sequence of float
        Frequencies, rad/s, ``inf`` and ``0`` included.
    cache : FrequencyCache, optional
        Where each frequency is looked for first and stored as soon as it is solved.
    progress : bool, optional
        Whether to show a progress bar (on stderr).

    Returns
    -------
    SolvedFrequencies
        Each result with its attribute ``solve_seconds`` (s) when it was solved now.

    Raises
    ------
    BEMError
        When a solve fails or a value is not finite.
    """
    from tqdm.auto import tqdm

    results: dict[float, xr.Dataset] = {}
    started = time.perf_counter()
    n_solved = 0
    bar = tqdm(
        omegas,
        desc=f"Capytaine ({solver.body.mesh_including_lid.nb_faces} panels)",
        unit="freq",
        disable=not progress,
        file=sys.stderr,
    )
    for omega in bar:
        bar.set_postfix_str(f"omega={frequency_label(omega)}")
        data = cache.load(omega) if cache is not None else None
        if data is None:
            tic = time.perf_counter()
            data = solver.solve(omega)
            n_solved += 1
            data.attrs["solve_seconds"] = time.perf_counter() - tic
            if cache is not None:
                cache.store(omega, data)
        results[omega] = data
    bar.close()
    elapsed = time.perf_counter() - started
    LOG.info("solved %d of %d frequencies in %.1f s", n_solved, len(omegas), elapsed)
    return SolvedFrequencies(results, n_solved, elapsed)
