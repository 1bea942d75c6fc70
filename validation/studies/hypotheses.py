"""Why the L1 simulator damps 2-5x more than Table 5's test: pre-registered hypotheses, scored.

Each hypothesis is a discrete, physically stated reading of the paper's inputs
(:class:`Hypothesis`), declared here BEFORE it is scored and never tuned to Table 5:
it changes the L1 inputs in one stated way (base level, acting particle mass, contact
model of the maps).  :func:`score_hypotheses` runs the L1 virtual test of each one
(:func:`hcdamp.validation.studies.representation.l1_modes`) and reads the damping of the four
excited modes with several estimators, because for a strongly nonlinear mode "the
damping ratio" is an estimator's answer:

* ``linearised`` - the L1 damped eigenvalue of the plate with the cells linearised at
  the resonance amplitude (today's L1 value);
* ``half-power-peak`` - the source paper's method as a test engineer reads it off one
  FRF: the -3 dB points of the raw transmissibility peak in the mode's band at the sensor
  where that peak is largest (:func:`hcdamp.ema.halfpower.estimate`, no other mode subtracted);
* ``half-power`` - the same bandwidth formula run through the project's EMA path
  (:func:`hcdamp.ema.modal.identify`) on the L1 transmissibilities at the scene's sensors;
* ``circle`` and ``lscf`` - the same EMA path with the circle fit and LSCF;
* ``peak-equivalent`` - estimator-free: ``zeta_eq = zeta_bare * T_bare / T`` with ``T``
  the peak transmissibility of the mode at the sensor where it is largest (``T_bare``
  at the same sensor on the bare plate); exact for a linear SDOF, and for a nonlinear
  mode the damping of the linear mode with the same resonant amplification.

The band and pole-selection protocol (one for every hypothesis, estimator and fill) is
:mod:`hcdamp.ema.protocol`'s (:func:`mode_bands`, :func:`pick_mode`), the one a measurement gets.  Errors are relative, against the 12
experimental values (fills 0.5, 0.75, 0.861) and the paper's 24 computed values (fills
0.5-1.0) of Table 5; a failed estimate is no number (NaN with its reason) and is counted.

The default simulator stays H0, the physics with the stated inputs; a hypothesis that
wins is an option named for what it is, not a fit.
"""

from dataclasses import dataclass

# The band and pole-selection protocol and the estimators are hcdamp.ema.protocol's, the one
# protocol ``hcdamp modal`` and ``hcdamp simulate`` apply too; their names stay importable from here.
from hcdamp.ema.protocol import (  # noqa: F401
    FAILED_WARNINGS, N_BOOTSTRAP, ema_damping, half_power_peak, mode_bands, peak_equivalent, peak_transmissibility,
    pick_mode, spread)

#: Table 5's drive level as printed, g ("0.5 g" base sine sweep).
PAPER_DRIVE_G = 0.5
#: Cells per patch in the paper's scene (20 x 20 cells of ... per 250 x 250 mm patch: 2400).
PATCH_CELLS = 2400
#: Cells per representative node in the paper's representation (its cell and six neighbours).
CELLS_PER_NODE = 7


@dataclass(frozen=True)
class Hypothesis:
    """One pre-registered reading of the paper's inputs.

    Attributes
    ----------
    name : str
        Short id (``H0``, ``H1``, ...).
    title : str
        What it is, in a few words.
    statement : str
        The physical statement.
    change : str
        How it changes the L1 inputs.
    base_accel_g : float
        Peak base acceleration fed to L1, g.
    acting_fraction : float
        Fraction of the patch's particle mass (cells) acting on the plate, in (0, 1].
    contact : str
        Map variant: ``"shipped"`` (today's maps) or the name of a contact variant
        (:data:`CONTACT_VARIANTS`).
    fills : tuple of float or None
        Fills it is scored at (None: all of Table 5's).
    """

    name: str
    title: str
    statement: str
    change: str
    base_accel_g: float = PAPER_DRIVE_G
    acting_fraction: float = 1.0
    contact: str = "shipped"
    fills: tuple = None


H0 = Hypothesis(
    "H0", "today's model",
    "Table 2's particle and contact parameters, all 2400 cells of the patch acting on the plate, "
    "0.5 g peak base acceleration.",
    "none (the default simulator)")
H1 = Hypothesis(
    "H1", "0.5 g read as RMS",
    "The paper's '0.5 g' drive is an RMS level (a common controller setting for sine sweeps), so the "
    "peak base acceleration is 0.5 sqrt(2) = 0.707 g; the cells see 41% more amplitude at every line.",
    "base_accel_g = 0.707", base_accel_g=PAPER_DRIVE_G * 2**0.5)
H2 = Hypothesis(
    "H2", "one cell per representative node (1/7 of the mass)",
    "The paper's representation read literally: each representative node carries ONE cell's force "
    "while standing for seven cells (its own and six neighbours), i.e. 343 nodes x 1 cell per "
    "2400-cell patch; only 1/7 of the particle mass loads the plate.",
    "acting cells = 2400/7 = 342.9 (particle mass x 1/7), same locations and amplitudes",
    acting_fraction=1.0 / CELLS_PER_NODE)
H12 = Hypothesis(
    "H12", "H1 and H2 together",
    "Both readings at once (they are independent: one is the drive's unit, the other the "
    "representation); scored because two partial explanations may combine.",
    "base_accel_g = 0.707 and acting cells = 2400/7",
    base_accel_g=PAPER_DRIVE_G * 2**0.5, acting_fraction=1.0 / CELLS_PER_NODE)
H3 = Hypothesis(
    "H3", "rough resting contacts (asperity stiffness floor)",
    "The resting bed's ~1 kHz dissipation comes from smooth-Hertz contacts compressed 20-50 nm by "
    "self-weight, below the surface roughness of moulded acrylic spheres (R_q ~ 0.1-1 um).  Real "
    "contacts at that load are carried by an asperity layer; H3 models it as a contact-stiffness "
    "floor: the normal stiffness never falls below Hertz's at an approach of sigma = 0.5 um "
    "(k_n,min = 1.5 k_n sqrt(sigma)), which moves the bed's contact resonances above the band, so a "
    "bed at rest acts as rigid mass.  Caveat stated before scoring: Greenwood-Williamson theory "
    "says light-load rough contacts are MORE compliant, not stiffer, so the sign of the effect is "
    "itself part of the hypothesis.",
    "maps rebuilt with the stiffness-floor contact law (75% fill only, coarse grid); as built: the "
    "spheres' Young's modulus x 7.9 (H3_MODULUS_SCALE), which gives the floor stiffness at the resting load",
    contact="stiffness-floor", fills=(0.75,))

#: H3's asperity (roughness) scale, m: the approach below which the stiffness does not fall.
ROUGHNESS_M = 0.5e-6
#: Typical self-weight compression of the resting bed's contacts (smooth Hertz), m: the middle
#: (geometric) of the 20-50 nm range of the bottom contacts.
REST_COMPRESSION_M = (20e-9 * 50e-9) ** 0.5
#: H3 as built: the spheres' modulus scale that gives a contact at the resting load the floor's
#: stiffness.  Hertz at a fixed load F has k = 1.5 k_n^(2/3) F^(1/3), k_n ~ E, so
#: k(E s)/k(E) = s^(2/3) = sqrt(sigma/delta_rest), s = (sigma/delta_rest)^(3/4) = 7.9.  Impacts keep
#: their restitution (Tsuji's law is self-similar); only the contact times shorten (x s^(-2/5)).
H3_MODULUS_SCALE = (ROUGHNESS_M / REST_COMPRESSION_M) ** 0.75
#: H3's fill (one map build).
H3_FILL = 0.75


def h3_grid():
    """The coarse map grid of H3's build (and of its same-grid control).

    10 accelerations over 0.3-30 g, the default 5 frequencies, 4 cells x 2 blocks, 8
    measured cycles (2 at rest), dt 0.5 us (the stiffer contacts' limit is 0.69 us).
    """
    from hcdamp.dem.coupling.surrogate import MapGrid

    return MapGrid(accel_g=(0.3, 0.7, 1.0, 1.3, 1.7, 2.2, 3.0, 5.5, 11.0, 30.0), cells=4, blocks=2, cycles=8,
                   rest_cycles=2, discard_cycles=4, dt_s=0.5e-6)


def build_h3_maps(fill=H3_FILL, grid=None, workers=1, progress=False):
    """H3's map and its control: the same coarse grid with Table 2's modulus and with H3's.

    Returns
    -------
    dict
        ``{"control": map, "stiffness-floor": map}`` (:func:`hcdamp.dem.coupling.surrogate.build_map`).
    """
    from hcdamp.dem.coupling.surrogate import build_map

    grid = h3_grid() if grid is None else grid
    return {name: build_map(fill, grid=grid, workers=workers, progress=progress, modulus_scale=scale)
            for name, scale in (("control", 1.0), ("stiffness-floor", H3_MODULUS_SCALE))}


H3_CONTROL = Hypothesis(
    "H3-control", "H0 on H3's coarse map grid (control, not a hypothesis)",
    "Today's contact law on the same coarse grid, time step and cells as H3's map, so that H3's "
    "effect is read against the same grid's error, not against the shipped maps.",
    "map rebuilt on H3's coarse grid with Table 2's modulus (75% fill)",
    contact="control", fills=(0.75,))

#: The hypotheses in scoring order (H3-control is H3's same-grid reference).
HYPOTHESES = {h.name: h for h in (H0, H1, H2, H12, H3, H3_CONTROL)}
#: Contact variants a hypothesis may name (besides "shipped"), with what each needs.
CONTACT_VARIANTS = {"stiffness-floor": "a map built by build_h3_maps (tests/bench/bench_hypotheses_h3.py)",
                    "control": "a map built by build_h3_maps (tests/bench/bench_hypotheses_h3.py)"}
#: Estimators of the damping of each mode.
ESTIMATORS = ("linearised", "half-power-peak", "half-power", "circle", "lscf", "peak-equivalent")
#: The identification estimators whose spread is a value's identification uncertainty (hcdamp.ema.protocol's).
IDENTIFIERS = ("half-power", "circle", "lscf")


def check_hypothesis(h):
    """Raise :class:`hcdamp.data.errors.InputError` unless `h` is a well-formed :class:`Hypothesis`."""
    from hcdamp.data.errors import InputError

    if not (h.base_accel_g > 0 and 0 < h.acting_fraction <= 1):
        raise InputError(f"hypothesis {h.name}: base acceleration must be > 0 g and the acting fraction in (0, 1]")
    if h.contact != "shipped" and h.contact not in CONTACT_VARIANTS:
        raise InputError(f"hypothesis {h.name}: unknown contact variant {h.contact!r}; "
                         f"known: shipped, {', '.join(CONTACT_VARIANTS)}")
    return h


# ---------------------------------------------------------------------------------------------
# Scoring
# ---------------------------------------------------------------------------------------------

def l1_virtual_test(setup, hypothesis, map_ds, fill, estimators=ESTIMATORS, bare=None):
    """One hypothesis at one fill: the L1 run and the damping of each mode per estimator.

    Parameters
    ----------
    setup : validation.studies.representation.Setup
    hypothesis : Hypothesis
    map_ds : xarray.Dataset
        The map the hypothesis asks for at `fill`.
    fill : float
    estimators : sequence of str
        Of :data:`ESTIMATORS`.
    bare : xarray.Dataset, optional
        The bare plate's solution (:func:`bare_solution`; computed if not given).

    Returns
    -------
    xarray.Dataset
        Over ``mode`` x ``estimator``: ``damping_ratio`` and ``reason`` (str, "" when a
        number); over ``mode``: ``frequency`` (L1 linearised, Hz), ``band`` (mode, edge),
        ``peak_T``, ``peak_T_bare`` (g/g) and ``sensor`` of the peak-equivalent estimate,
        ``identification_spread`` and ``identification_spread_relative`` (max - min of the
        finite :data:`IDENTIFIERS` values, and over their median: the identification
        uncertainty, :func:`hcdamp.ema.protocol.spread`) with ``spread_reason`` where none;
        attrs ``acting_cells``, ``acting_mass_kg``, ``base_accel_g``.
    """
    import numpy as np
    import xarray as xr

    from hcdamp.validation.studies.representation import l1_modes

    check_hypothesis(hypothesis)
    cells = setup.scene.patches[0].cells * hypothesis.acting_fraction
    modes, sol = l1_modes(setup, map_ds, cells, hypothesis.base_accel_g, fill, return_solution=True)
    bare = bare_solution(setup, map_ds) if bare is None else bare
    f_lo, f_hi = float(setup.frequency_hz[0]), float(setup.frequency_hz[-1])
    targets = modes["frequency"].values
    bands = mode_bands(targets, f_lo, f_hi)
    bare_f = setup.modes["frequency"].values[setup.targets]
    zeta_bare = setup.modes["damping_ratio"].values[setup.targets]
    peak = peak_transmissibility(sol, bands)
    peak_bare = peak_transmissibility(bare, mode_bands(bare_f, f_lo, f_hi))
    z_eq, sensor = peak_equivalent(peak, peak_bare, zeta_bare)
    M = targets.size
    zeta = np.full((M, len(estimators)), np.nan)
    reason = np.full((M, len(estimators)), "", dtype=object)
    for j, est in enumerate(estimators):
        if est == "linearised":
            zeta[:, j] = modes["damping_ratio"].values
            reason[:, j] = ["" if r else "the linearised resonance did not settle" for r in modes["resolved"].values]
        elif est == "peak-equivalent":
            zeta[:, j] = z_eq
        elif est == "half-power-peak":
            zeta[:, j], reason[:, j] = half_power_peak(sol, bands, sensor)
        elif est in ("half-power", "circle", "lscf"):
            zeta[:, j], reason[:, j], _ = ema_damping(sol, est, bands, targets)
        else:
            from hcdamp.data.errors import InputError

            raise InputError(f"unknown estimator {est!r}; choose from {', '.join(ESTIMATORS)}")
    bad = ~np.isfinite(zeta) & (reason == "")
    reason[bad] = "no finite estimate"
    zeta[reason != ""] = np.nan
    names = sol["response"].values
    ident = [j for j, est in enumerate(estimators) if est in IDENTIFIERS]
    sp = [spread(zeta[k, ident]) if ident else (np.nan, np.nan, "no identification estimator scored")
          for k in range(M)]
    return xr.Dataset(
        {"damping_ratio": (("mode", "estimator"), zeta, {"units": "1"}),
         "reason": (("mode", "estimator"), reason),
         "frequency": ("mode", targets, {"units": "Hz", "long_name": "L1 linearised resonance"}),
         "band": (("mode", "edge"), bands, {"units": "Hz"}),
         "peak_T": ("mode", peak[np.arange(M), sensor], {"units": "g/g"}),
         "peak_T_bare": ("mode", peak_bare[np.arange(M), sensor], {"units": "g/g"}),
         "sensor": ("mode", np.asarray(names[sensor], dtype=object)),
         "identification_spread": ("mode", [s[0] for s in sp], {"units": "1"}),
         "identification_spread_relative": ("mode", [s[1] for s in sp], {"units": "1"}),
         "spread_reason": ("mode", np.array([s[2] for s in sp], dtype=object))},
        coords={"mode": modes["mode"].values, "label": ("mode", modes["label"].values),
                "estimator": list(estimators), "edge": ["lo", "hi"]},
        attrs={"acting_cells": float(cells), "acting_mass_kg": modes.attrs["acting_mass_kg"],
               "base_accel_g": float(hypothesis.base_accel_g)},
    )


def bare_solution(setup, map_ds, base_accel_g=PAPER_DRIVE_G):
    """The bare plate's L1 solution (no cell acting; linear, so any base level and map)."""
    from hcdamp.validation.studies.representation import l1_modes

    return l1_modes(setup, map_ds, 0, base_accel_g, return_solution=True)[1]


def _hypothesis_maps(h, fills, maps):
    """Per fill, the map `h` asks for, or (None, reason) when it is not available."""
    from hcdamp.dem.coupling.surrogate import load_map

    out = {}
    for fill in fills:
        if h.fills is not None and not any(abs(fill - f) < 1e-6 for f in h.fills):
            out[fill] = (None, f"{h.name} is scored only at fills {', '.join(f'{f:g}' for f in h.fills)}")
        elif h.contact == "shipped":
            out[fill] = (load_map(fill), "")
        else:
            m = (maps or {}).get(h.contact, {}).get(round(fill, 6))
            out[fill] = (m, "" if m is not None else
                         f"no {h.contact} map at fill {fill:g} (needs {CONTACT_VARIANTS[h.contact]})")
    return out


def score_hypotheses(setup, hypotheses=None, fills=None, estimators=ESTIMATORS, maps=None, progress=None):
    """Every hypothesis at every fill with every estimator, and its errors against Table 5.

    Parameters
    ----------
    setup : validation.studies.representation.Setup
    hypotheses : sequence of Hypothesis, optional
        Default all of :data:`HYPOTHESES`.
    fills : sequence of float, optional
        Default the paper's six fills 0.5-1.0 (:data:`hcdamp.dem.coupling.surrogate.PAPER_FILLS`).
    estimators : sequence of str
    maps : dict, optional
        ``{contact variant: {round(fill, 6): map}}`` for hypotheses with a non-shipped contact.
    progress : callable, optional
        Called with a label after each (hypothesis, fill).

    Returns
    -------
    xarray.Dataset
        Over ``hypothesis`` x ``fill`` x ``mode`` x ``estimator``: ``damping_ratio``,
        ``reason``, ``error_exp`` and ``error_comp`` (relative; NaN where no paper value
        or no estimate); over ``hypothesis`` x ``fill`` x ``mode``: ``frequency``,
        ``peak_T``, ``peak_T_bare``, ``identification_spread`` (and ``_relative``,
        ``spread_reason``: :func:`l1_virtual_test`); ``exp``, ``comp`` (fill, mode); ``acting_cells``,
        ``base_accel_g`` (hypothesis); ``applies`` (hypothesis, fill: the fills it is
        defined at); attrs the protocol.
    """
    import numpy as np
    import xarray as xr

    from hcdamp.dem.coupling.surrogate import PAPER_FILLS
    from hcdamp.validation.studies.representation import _paper_values

    hyps = [check_hypothesis(h) for h in (hypotheses or HYPOTHESES.values())]
    fills = [float(f) for f in (fills or PAPER_FILLS)]
    bare = None
    rows = []
    for h in hyps:
        per_fill = []
        for fill, (m, why) in _hypothesis_maps(h, fills, maps).items():
            if m is None:
                per_fill.append(why)
                continue
            bare = bare_solution(setup, m) if bare is None else bare
            per_fill.append(l1_virtual_test(setup, h, m, fill, estimators, bare))
            if progress is not None:
                progress(f"{h.name} {fill:g}")
        rows.append(per_fill)
    template = next((r for row in rows for r in row if not isinstance(r, str)), None)
    if template is None:
        from hcdamp.data.errors import InputError

        raise InputError("no hypothesis could be computed: " + "; ".join(sorted({r for row in rows for r in row})))
    blank = template.copy(deep=True)
    for name in ("damping_ratio", "frequency", "peak_T", "peak_T_bare", "identification_spread",
                 "identification_spread_relative"):
        blank[name][:] = np.nan
    filled = []
    for row in rows:
        cols = []
        for r in row:
            if isinstance(r, str):
                b = blank.copy(deep=True)
                b["reason"][:] = r
                b["spread_reason"][:] = r
                b["sensor"][:] = ""
                b.attrs = {}
                cols.append(b)
            else:
                cols.append(r)
        filled.append(xr.concat(cols, dim="fill", combine_attrs="drop"))
    ds = xr.concat(filled, dim="hypothesis", combine_attrs="drop")
    ds = ds.assign_coords(hypothesis=[h.name for h in hyps], fill=fills)
    exp, comp = _paper_values(fills, list(template["label"].values))
    ds["exp"] = (("fill", "mode"), exp, {"long_name": "Table 5 experiment"})
    ds["comp"] = (("fill", "mode"), comp, {"long_name": "Table 5 paper's DEM"})
    ds["error_exp"] = ds["damping_ratio"] / ds["exp"] - 1.0
    ds["error_comp"] = ds["damping_ratio"] / ds["comp"] - 1.0
    ds["acting_cells"] = ("hypothesis", [setup.scene.patches[0].cells * h.acting_fraction for h in hyps])
    ds["base_accel_g"] = ("hypothesis", [h.base_accel_g for h in hyps], {"units": "g"})
    ds["title"] = ("hypothesis", [h.title for h in hyps])
    ds["applies"] = (("hypothesis", "fill"), [[h.fills is None or any(abs(f - g) < 1e-6 for g in h.fills)
                                               for f in fills] for h in hyps])
    ds.attrs.update(
        bands="per mode: edges at the geometric means of neighbouring excited modes' L1 linearised "
              "resonances, outer edges mirrored in log f, clipped to the solved band",
        pole_selection="the identified mode nearest the L1 linearised resonance inside the band",
        peak_equivalent="zeta_bare * T_bare / T at the sensor with the largest loaded peak in the band",
        frequency_step_hz=float(np.median(np.diff(setup.frequency_hz))))
    return ds


def hypothesis_table(ds):
    """Mean and worst |error| per hypothesis and estimator, against exp and comp.

    Returns
    -------
    xarray.Dataset
        Over ``hypothesis`` x ``estimator`` x ``target`` (exp, comp): ``mean_abs_error``,
        ``max_abs_error``, ``count`` (paper values with an estimate) and ``missing``
        (paper values without one: failed, or its map not available), both over the fills
        the hypothesis applies to (``applies``).
    """
    import xarray as xr

    out = []
    for target in ("exp", "comp"):
        err = abs(ds[f"error_{target}"])
        has = ds[target].notnull() & ds["applies"] if "applies" in ds else ds[target].notnull()
        out.append(xr.Dataset({
            "mean_abs_error": err.where(has).mean(("fill", "mode"), skipna=True),
            "max_abs_error": err.where(has).max(("fill", "mode"), skipna=True),
            "count": (err.notnull() & has).sum(("fill", "mode")),
            "missing": (err.isnull() & has).sum(("fill", "mode")),
        }))
    return xr.concat(out, dim="target").assign_coords(target=["exp", "comp"])
