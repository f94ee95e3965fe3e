"""Ship-collision force estimates from published empirical formulas.

Units throughout: speed in m/s, displacement and deadweight (DWT) in metric
tonnes (t, 1000 kg), mass in kg where a function says so, force in N.

The reference case is Gu et al. (2015), "Time domain calculation of connector
loads of a very large floating structure", J. Marine Sci. Appl. 14(2) 183-188,
section 3.2: a bulk carrier of displacement 50,000 t (DWT 35,000 t) at 4 m/s
against a column. Its Table 1 lists seven estimates (``GU_2015_TABLE_1``, in MN).
This module implements only formulas whose published form could be found and
cited; each function's docstring compares its value for that case with the
table:

============================================  ========  =====================================
Table 1 row                                   MN        here
============================================  ========  =====================================
Worthing formula                              82 +/-41  not implemented (no source found)
Highway bridge design specifications          90        :func:`aashto_lrfd_si`, 89.8 MN;
                                                        :func:`aashto_lrfd`, 89.0 MN
AASHTO                                        92        not reproduced (89.0 and 89.8 MN)
Norway bridge load specifications             84        not implemented (no source found)
Norway public roads administration norms      114       not implemented (no source found)
Nordic public roads administration specs      94        not implemented (no source found)
Modified Worthing formula                     104       not implemented (no source found)
============================================  ========  =====================================

The paper's text names the second row "US highway bridge design specifications",
so it is compared with the AASHTO LRFD equation, in its kip-foot form
(:func:`aashto_lrfd`) and its SI form with the rounded coefficient 1.2e5
(:func:`aashto_lrfd_si`). :func:`eurocode_hard_impact` (EN 1991-1-7 Annex C) is also
provided; it needs an equivalent stiffness the paper does not give, so it has no
Table 1 row and is not in ``COLLISION_FORMULAS``.

"Worthing" is very likely a mistranslation of Woisin (G. Woisin's ship-bow
collision tests in Germany). The rows "Worthing formula" and "Modified Worthing formula" are
not implemented: no public source found states the formula. Svensson (2009),
"Protection of bridge piers against ship collision", Steel Construction 2(1) 21-32,
doi:10.1002/stco.200910004 (text found at ro.scribd.com/document/157057542 and
doczz.net/doc/3925357), says in its opening section that, from Woisin's tests,
the equivalent static force of a head-on impact on a rigid wall is in a first
approximation proportional to sqrt(DWT) with a scatter of 50 % (which fits the
row's "82 +/- 41"), but the formula itself, its coefficient and how it depends on
speed were not in any copy of the text found. The forms ``0.88 sqrt(DWT) (V/8)``
and ``0.88 sqrt(DWT) (V/8)**(2/3)`` MN reproduce the two rows (82.3 and 103.7 MN)
but are unsourced here, so they are not coded. Nor were the Norwegian and Nordic
road administration rules or the Chinese highway bridge code's formula found.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from .errors import InputError

KIP = 4448.2216152605  # N per kip (1000 lbf, lbf = 0.45359237 kg x 9.80665 m/s^2)
FOOT = 0.3048  # m per international foot

#: AASHTO LRFD Eq. 3.14.8-1 coefficient as published: 8.15 kip per (ft/s) per sqrt(tonne).
AASHTO_LRFD_KIP_COEFFICIENT = 8.15
#: The same coefficient in N per (m/s) per sqrt(tonne): 8.15 kip / (ft/s) = 1.189e5 N s/m.
AASHTO_LRFD_SI_COEFFICIENT = AASHTO_LRFD_KIP_COEFFICIENT * KIP / FOOT
#: The SI form's published coefficient, N per (m/s) per sqrt(tonne) (KDS 24 12 21 4.18.8),
#: 0.9% above the exact conversion of 8.15 kip / (ft/s).
AASHTO_SI_PUBLISHED_COEFFICIENT = 1.2e5

#: Gu et al. (2015) section 3.2: speed (m/s), displacement (t), deadweight (t).
GU_2015_CASE = {"speed": 4.0, "displacement": 50_000.0, "dwt": 35_000.0}

#: Gu et al. (2015) Table 1, collision load in MN (the Worthing row is 82 +/- 41).
GU_2015_TABLE_1 = {
    "Worthing formula": 82.0,
    "Highway bridge design specifications": 90.0,
    "AASHTO": 92.0,
    "Norway bridge load specifications": 84.0,
    "Norway public roads administration norms": 114.0,
    "Nordic public roads administration specifications": 94.0,
    "Modified Worthing formula": 104.0,
}


def _positive(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite number > 0, else an InputError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{name} must be a finite number > 0, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or not value > 0:
        raise InputError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def aashto_lrfd(speed: float, dwt: float) -> float:
    """Head-on ship collision force on a pier (N), AASHTO LRFD.

    Formula (AASHTO LRFD Bridge Design Specifications, Section 3.14 Vessel
    Collision, Eq. 3.14.8-1; 9th edition, 2020)::

        P_S = 8.15 V sqrt(DWT)      P_S in kip, V in ft/s, DWT in tonnes

    i.e. ``P_S = 1.189e5 V sqrt(DWT)`` N with V in m/s (exact conversion of the
    8.15 kip coefficient, ``AASHTO_LRFD_SI_COEFFICIENT``). The force is an
    equivalent static load, linear in V and proportional to sqrt(DWT); the
    displacement does not enter.

    Parameters
    ----------
    speed : float
        Impact speed V (m/s), > 0.
    dwt : float
        Deadweight tonnage DWT (t), > 0.

    Returns
    -------
    float
        P_S in N.

    Raises
    ------
    InputError
        If an argument is not a finite number > 0.

    Notes
    -----
    Table 1 of Gu et al. (2015), V = 4 m/s, DWT = 35,000 t: this gives 89.0 MN.
    The row "Highway bridge design specifications" (90 MN; "US highway bridge
    design specifications" in the paper's text) agrees to 1.1%: its 1 MN
    rounding plus the SI form's coefficient 1.2e5 N (:func:`aashto_lrfd_si`,
    0.9% above 1.189e5) cover the difference.
    The row "AASHTO" (92 MN) is 3.3% above this value and is not reproduced at
    V = 4 m/s; the paper does not say which speed, tonnage or edition it used.

    The formula as implemented publicly in sandslamsal/VesselImpact,
    ``src/utils/vesselCollision.js`` (an implementation of AASHTO LRFD 9th ed.
    Section 3.14, DWT in tonnes and V in ft/s per ``ShipImpact.jsx``).
    """
    return _head_on(AASHTO_LRFD_SI_COEFFICIENT, speed, dwt)


def aashto_lrfd_si(speed: float, dwt: float) -> float:
    """Head-on ship collision force on a pier (N), SI form with coefficient 1.2e5.

    Formula (KDS 24 12 21:2021, Korean design standard for steel bridges, limit
    state design, 4.18 "Vessel collision load: CV", 4.18.8 "Ship collision force
    on piers", head-on case)::

        P_s = 1.2e5 V sqrt(DWT)     P_s in N, V in m/s, DWT in tonnes

    the equation of :func:`aashto_lrfd` (AASHTO LRFD Eq. 3.14.8-1, whose
    Section 3.14 "Vessel Collision: CV" the KDS clause follows) written in SI with
    its coefficient rounded to 1.2e5 N s/m (``AASHTO_SI_PUBLISHED_COEFFICIENT``),
    0.9% above the exact conversion 1.189e5 of 8.15 kip / (ft/s). Linear in V,
    proportional to sqrt(DWT); the displacement does not enter.

    Parameters
    ----------
    speed : float
        Impact speed V (m/s), > 0.
    dwt : float
        Deadweight tonnage DWT (t), > 0.

    Returns
    -------
    float
        P_s in N.

    Raises
    ------
    InputError
        If an argument is not a finite number > 0.

    Notes
    -----
    Table 1 of Gu et al. (2015), V = 4 m/s, DWT = 35,000 t: this gives 89.80 MN.
    The row "Highway bridge design specifications" (90 MN) agrees to 0.22%,
    within the table's rounding to 1 MN (half a unit is 0.56% of 90). The row
    "AASHTO" (92 MN) is 2.4% above, more than its rounding (0.54%): not
    reproduced by either coefficient.

    Citation: KDS 24 12 21:2021, clause 4.18.8. The clause's text was read in the
    public rule unit KU-HIAI/tomok ``api_server/ruleunits/kds/241221/041808.py``
    (commit a630f805), whose flowchart states ``P_s = 1.2 x 10^5 V sqrt(DWT)``
    with inputs "ship collision speed" and "deadweight tonnage" (its Python
    docstring mislabels the two arguments as draft and hydrodynamic mass
    coefficient; the formula and the flowchart agree with each other).
    """
    return _head_on(AASHTO_SI_PUBLISHED_COEFFICIENT, speed, dwt)


def _head_on(coefficient: float, speed: Any, dwt: Any) -> float:
    """The AASHTO head-on law ``coefficient V sqrt(DWT)`` (N), arguments checked."""
    return coefficient * _positive("speed", speed) * math.sqrt(_positive("dwt", dwt))


def eurocode_hard_impact(speed: float, mass: float, stiffness: float) -> float:
    """Peak force of a hard impact (N), EN 1991-1-7 Annex C.

    Formula (EN 1991-1-7:2006 Eurocode 1, Actions on structures, Part 1-7:
    Accidental actions, Annex C, hard impact)::

        F = v_r sqrt(k m)           F in N, v_r in m/s, k in N/m, m in kg

    the peak of an undamped spring of equivalent stiffness ``k`` stopping a mass
    ``m``: the kinetic energy m v_r^2 / 2 equals the spring energy F^2 / (2 k).
    Its duration is sqrt(m / k). For an impact on a body that can itself move,
    ``m`` is the reduced mass.

    Parameters
    ----------
    speed : float
        Impact speed v_r (m/s), > 0.
    mass : float
        Colliding mass m (kg, not tonnes), > 0; include added mass if wanted.
    stiffness : float
        Equivalent elastic stiffness k of the impacting object (N/m), > 0.

    Returns
    -------
    float
        F in N.

    Raises
    ------
    InputError
        If an argument is not a finite number > 0.

    Notes
    -----
    No Table 1 row: Gu et al. (2015) give no stiffness, and the Eurocode's
    ship values were not found, so ``k`` must be supplied (the Annex's vehicle
    value is 300 kN/m). The formula as quoted in Glavin001/vibe-land,
    ``scripts/verify/scenario-physics.mjs``, quoting EN 1991-1-7:2006 Annex C,
    ``F = v_r sqrt(k m), duration dt = sqrt(m / k)``.
    """
    speed = _positive("speed", speed)
    mass = _positive("mass", mass)
    stiffness = _positive("stiffness", stiffness)
    return speed * math.sqrt(stiffness * mass)


def _aashto_entry(speed: float, displacement: float, dwt: float) -> float:
    return aashto_lrfd(speed, dwt)


def _aashto_si_entry(speed: float, displacement: float, dwt: float) -> float:
    return aashto_lrfd_si(speed, dwt)


#: Formulas that need only the ship's speed (m/s), displacement (t) and DWT (t):
#: name -> callable(speed, displacement, dwt) -> force (N).
COLLISION_FORMULAS: dict[str, Callable[[float, float, float], float]] = {
    "aashto_lrfd": _aashto_entry,
    "aashto_lrfd_si": _aashto_si_entry,
}


def collision_force_estimates(speed: float, displacement: float, dwt: float) -> dict[str, float]:
    """Every formula in ``COLLISION_FORMULAS`` for one ship, name -> force (N).

    Parameters
    ----------
    speed : float
        Impact speed (m/s), > 0.
    displacement : float
        Displacement (t), > 0 and >= ``dwt`` (a ship's deadweight is part of its
        displacement).
    dwt : float
        Deadweight tonnage (t), > 0.

    Returns
    -------
    dict of str to float
        Formula name -> force (N), one entry per ``COLLISION_FORMULAS`` entry.

    Raises
    ------
    InputError
        Naming the argument that is not a finite positive number, or naming
        ``dwt`` and ``displacement`` when dwt exceeds displacement (often the
        two swapped).
    """
    speed = _positive("speed", speed)
    displacement = _positive("displacement", displacement)
    dwt = _positive("dwt", dwt)
    if dwt > displacement:
        raise InputError(
            f"dwt ({dwt:g} t) must not exceed displacement ({displacement:g} t); "
            "are the two swapped?"
        )
    return {
        name: float(formula(speed, displacement, dwt))
        for name, formula in COLLISION_FORMULAS.items()
    }
