"""Declared calibration parameters of the L1 particle model and how each enters it.

Every parameter has a physical meaning and bounds, and enters the L1 forward model
cheaply, without rebuilding a map: the maps give the cells' effective complex mass per
unit particle mass, ``mu - i kappa``, against amplitude and frequency
(:class:`hcdamp.dem.coupling.surrogate.DescribingFunction`), and the harmonic balance
applies ``D_p = m_p (mu - i kappa)``.  So

* ``free_mass_fraction`` b (the fraction of the particle mass that moves as the cell
  model's bed; the rest is locked to the cell and moves with the plate as rigid mass)
  gives ``D_p = m_p (b (mu - i kappa) + (1 - b))``: the particles' whole mass stays on
  the plate (at small amplitude, where the bed moves with its cell, ``D_p = m_p`` for
  every b), and only a share b of it dissipates.  Physically: the shipped maps use the
  regularised Coulomb friction (docs/theory.md), which slips under any tangential load
  and so cannot hold a static arch; in a cell only 2.4 particle diameters wide, part of
  a real bed can be locked to the walls by friction arches and move with its cell;
* ``acting_mass_fraction`` a (the fraction of the particle mass whose force reaches
  the plate) multiplies ``mu`` and ``kappa`` (``D_p = (a m_p)(mu - i kappa)``: exactly
  the same as a particle mass ``a m_p``, the representation studies' "acting cells").
  This is the source paper's representation read literally (one cell's force per
  representative node of seven cells); the rest of the particle mass is absent from
  the plate, so it does not conserve the particles' mass.  It and
  ``free_mass_fraction`` are two readings of one fact and are never fitted together;
  as it loses mass, it is fitted only when named (not a default candidate);
* ``dissipation_scale`` s (a factor on the describing function's dissipative part)
  multiplies ``kappa`` only;
* ``drive_factor`` d (a factor on the base drive amplitude) multiplies the scene's
  ``amplitude_g``; the cells then see other amplitudes and the nonlinear maps answer.

The grid of each parameter is uniform in its logarithm (they are scale factors; the
prior is uniform in the logarithm too, :mod:`hcdamp.validation.calibration.posterior`)
and always holds the neutral value 1 as a node, so the single-parameter candidates are
slices of the pairs' grids (each forward evaluation is shared).
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Parameter:
    """One declared parameter.

    Attributes
    ----------
    name : str
    meaning : str
        The physical statement.
    lo, hi : float
        Bounds (dimensionless factors, ``0 < lo <= 1 <= hi``).
    candidate : bool
        Offered in the default candidate set (:func:`candidates`); otherwise fitted only
        when named (``--parameters``).
    """

    name: str
    meaning: str
    lo: float
    hi: float
    candidate: bool = True


PARAMETERS = {p.name: p for p in (
    Parameter("free_mass_fraction",
              "fraction of the particle mass that moves as the cell model's bed; the rest moves with the cell "
              "as rigid mass (mu -> b mu + 1 - b, kappa -> b kappa; the particles' mass is conserved)",
              0.02, 1.0),
    Parameter("acting_mass_fraction",
              "fraction of the particle mass whose force reaches the plate (multiplies the maps' mu and kappa; "
              "the rest of the mass is absent from the plate)",
              0.02, 1.0, candidate=False),
    Parameter("dissipation_scale",
              "factor on the describing function's dissipative part kappa (the cells' loss per kilogram)",
              0.1, 3.0),
    Parameter("drive_factor", "factor on the base drive amplitude (amplitude_g)", 0.5, 2.0),
)}
#: Values of the parameters that are not fitted (the a-priori model).
NEUTRAL = {name: 1.0 for name in PARAMETERS}
#: At most this many parameters are fitted at once.
MAX_FITTED = 2
#: Pairs that are never fitted together (two readings of one fact).
EXCLUSIVE = (frozenset({"free_mass_fraction", "acting_mass_fraction"}),)


def parse_parameters(text):
    """``"a,b"`` -> ``("a", "b")``: known names, no repeats, at most :data:`MAX_FITTED`."""
    from hcdamp.data.errors import InputError

    names = tuple(t.strip() for t in str(text).split(",") if t.strip())
    bad = [n for n in names if n not in PARAMETERS]
    if bad or not names:
        raise InputError(f"--parameters: unknown parameter {', '.join(bad) or '(none)'}; "
                         f"known: {', '.join(PARAMETERS)}")
    if len(set(names)) != len(names) or len(names) > MAX_FITTED:
        raise InputError(f"--parameters: give one or {MAX_FITTED} different names, got {text!r}")
    if frozenset(names) in EXCLUSIVE:
        raise InputError(f"--parameters: {' and '.join(names)} are two readings of one fact; fit one of them")
    return names


def candidates(pairs=False):
    """The parameterisations scored by default: each candidate parameter alone; with `pairs`,
    each pair of them too (not :data:`EXCLUSIVE`)."""
    from itertools import combinations

    names = [n for n, p in PARAMETERS.items() if p.candidate]
    singles = [(n,) for n in names]
    return singles + ([c for c in combinations(names, 2) if frozenset(c) not in EXCLUSIVE] if pairs else [])


def nodes(name, n):
    """`n` forward-evaluation nodes of a parameter: uniform in log, the value 1 a node.

    The two sides of 1 get nodes in proportion to their log-widths (at least one each
    side that has width), so 1 is always a node.

    Returns
    -------
    numpy.ndarray
        Ascending values.
    """
    import numpy as np

    p = PARAMETERS[name]
    llo, lhi = np.log(p.lo), np.log(p.hi)
    if lhi <= 0:  # 1 is the upper bound
        return np.exp(np.linspace(llo, 0.0, n))
    if llo >= 0:
        return np.exp(np.linspace(0.0, lhi, n))
    below = max(1, int(round((n - 1) * -llo / (lhi - llo))))
    above = max(1, n - 1 - below)
    return np.exp(np.concatenate([np.linspace(llo, 0.0, below + 1), np.linspace(0.0, lhi, above + 1)[1:]]))


def values(names, point):
    """Full parameter dict: `names` set to `point`, the rest neutral."""
    out = dict(NEUTRAL)
    out.update({n: float(v) for n, v in zip(names, point)})
    return out


def parameterised_map(map_ds, acting_mass_fraction=1.0, dissipation_scale=1.0, free_mass_fraction=1.0):
    """A describing-function map with the particle parameters applied.

    With b the free, a the acting mass fraction and s the dissipation scale, the map's
    dynamic mass per kilogram of particles becomes
    ``a (b mu + 1 - b) - i a b s kappa`` (and its intervals alike).

    Parameters
    ----------
    map_ds : xarray.Dataset
        A map (:func:`hcdamp.dem.coupling.surrogate.load_map`).
    acting_mass_fraction : float
        Multiplies ``mass_ratio`` and ``damping_ratio`` (and their intervals): the cells'
        dynamic mass per kilogram of the cell's particles, so the force that reaches the
        plate is that of `acting_mass_fraction` of the particle mass.
    dissipation_scale : float
        Multiplies ``damping_ratio`` (kappa, the dissipative part) and its interval.
    free_mass_fraction : float
        Share of the particle mass that moves as the map's bed; the rest moves with the
        cell (``mass_ratio`` 1, ``damping_ratio`` 0).

    Returns
    -------
    xarray.Dataset
        A new map (the input is not changed); attrs record the factors.
    """
    a, s, b = float(acting_mass_fraction), float(dissipation_scale), float(free_mass_fraction)
    if a == 1.0 and s == 1.0 and b == 1.0:
        return map_ds
    out = map_ds.copy(deep=False)
    for name in ("mass_ratio", "mass_ratio_ci"):
        out[name] = a * (b * map_ds[name] + (1.0 - b))
    for name in ("damping_ratio", "damping_ratio_ci"):
        out[name] = map_ds[name] * (a * b * s)
    out.attrs = dict(map_ds.attrs, acting_mass_fraction=a, dissipation_scale=s, free_mass_fraction=b)
    return out
