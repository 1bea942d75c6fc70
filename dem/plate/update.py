"""Model updating: fit plate parameters to measured natural frequencies.

The stiffness is linear in each updatable parameter, ``K = (E_f/E_f0) K_bending +
(G_xz/G_xz0) K_shear_x + (G_yz/G_yz0) K_shear_y + (k_r/k_r0) K_edge`` and the mass does
not depend on them, so the eigenvalue sensitivities are analytic:
``d(omega_k^2)/d ln p = phi_k^T K_p phi_k`` for mass-normalised ``phi_k``.  The fit is a
bounded Gauss-Newton (trust-region reflective, :func:`scipy.optimize.least_squares`)
on the relative frequency residuals in log-parameters.  Measured modes are paired
with model modes by their (m,n) label at every iteration, never by index.
"""

from dataclasses import dataclass, replace
import warnings

import numpy as np
import scipy.optimize
import xarray as xr

from hcdamp.data import PlateProperties, load_plate
from hcdamp.data.errors import InputError
from hcdamp.dem.plate.model import DEFAULT_MESH, build_plate
from hcdamp.dem.plate.modes import half_wave_labels, solve_eigen

#: a fitted change beyond this (relative) is flagged as physically doubtful
PLAUSIBLE_CHANGE = 0.5

#: updatable parameters: name -> (stiffness part, PlateProperties field or None, units)
PARAMETERS = {
    "gxz": ("shear_x", "gxz_pa", "Pa"),
    "gyz": ("shear_y", "gyz_pa", "Pa"),
    "ef": ("bending", "face_youngs_modulus_pa", "Pa"),
    "kr": ("edge", None, "N m/rad/m"),
}


@dataclass
class UpdateResult:
    """Outcome of :func:`update_plate`.

    Attributes
    ----------
    frequencies : xarray.Dataset
        Over ``target`` (the measured labels): ``measured``, ``initial``, ``fitted`` (Hz)
        and ``residual`` (fitted/measured - 1) and ``initial_residual``.
    parameters : xarray.Dataset
        Over ``parameter``: ``initial``, ``fitted`` and ``change`` (fitted/initial - 1), with ``units``.
    props : data.PlateProperties
        The updated properties.
    edge_rotational_stiffness : float or None
        Updated (or unchanged) edge stiffness, N m/rad/m.
    success : bool
    iterations : int
        Model evaluations used by the optimiser.
    """

    frequencies: xr.Dataset
    parameters: xr.Dataset
    props: PlateProperties
    edge_rotational_stiffness: float | None
    success: bool
    iterations: int


def _check_inputs(measured_hz, labels, params, edge_rotational_stiffness):
    f = np.atleast_1d(np.asarray(measured_hz, dtype=float))
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f) & (f > 0)):
        raise InputError("measured frequencies must be a non-empty list of positive numbers (Hz)")
    labels = [str(s).replace(" ", "") for s in labels]
    if len(labels) != f.size:
        raise InputError(f"got {f.size} measured frequencies but {len(labels)} labels")
    if len(set(labels)) != len(labels):
        raise InputError(f"mode labels must be distinct, got {labels}")
    unknown = [p for p in params if p not in PARAMETERS]
    if unknown or not params:
        raise InputError(f"unknown update parameters {unknown}; choose from {', '.join(PARAMETERS)}")
    if len(set(params)) != len(params):
        raise InputError(f"update parameters repeated: {list(params)}")
    if "kr" in params and not (edge_rotational_stiffness is not None and edge_rotational_stiffness > 0):
        raise InputError("fitting the edge stiffness 'kr' needs a positive initial edge_rotational_stiffness")
    if len(params) > f.size:
        raise InputError(f"{len(params)} parameters cannot be fitted to {f.size} frequencies")
    return f, labels


def _paired(plate, K, count, labels):
    """Frequencies and shapes of the model modes carrying `labels` (increasing count as needed)."""
    n_free = K.shape[0]
    while True:
        freq, phi = solve_eigen(K, plate.fe.M, count)
        m, n, purity = half_wave_labels(plate, phi)
        names = np.array([f"({a},{b})" for a, b in zip(m, n)])
        picks = []
        for lab in labels:
            hits = np.flatnonzero(names == lab)
            if hits.size == 0:
                break
            picks.append(hits[np.argmax(purity[hits])])
        if len(picks) == len(labels):
            idx = np.array(picks)
            return freq[idx], phi[:, idx]
        if 2 * count >= n_free - 2 or count >= 96:
            raise InputError(f"no model mode with label {lab} among the lowest {count} modes")
        count *= 2


def update_plate(
    measured_hz,
    labels,
    params=("gxz", "gyz", "ef"),
    props=None,
    mesh=DEFAULT_MESH,
    edge_rotational_stiffness=None,
    bounds_factor=4.0,
):
    """Fit plate parameters to measured natural frequencies.

    Parameters
    ----------
    measured_hz : sequence of float
        Measured natural frequencies, Hz.
    labels : sequence of str
        Their (m,n) labels, e.g. ``"(3,1)"`` (pairing is by label, not by index).
    params : sequence of str
        Any of ``gxz`` (core G_xz), ``gyz`` (core G_yz), ``ef`` (face Young's modulus),
        ``kr`` (edge rotational stiffness; needs a positive initial value).
    props : data.PlateProperties, optional
        Starting properties; Table 1 by default.
    mesh : str or (int, int)
        Mesh of the model.
    edge_rotational_stiffness : float, optional
        Initial edge springs, N m/rad/m (None: clamped edges).
    bounds_factor : float
        Each parameter stays within [initial / bounds_factor, initial * bounds_factor].

    Returns
    -------
    UpdateResult
    """
    f_meas, labels = _check_inputs(measured_hz, labels, tuple(params), edge_rotational_stiffness)
    if not (np.isfinite(bounds_factor) and bounds_factor > 1):
        raise InputError(f"bounds factor must be > 1, got {bounds_factor!r}")
    props = load_plate() if props is None else props
    plate = build_plate(props, mesh=mesh, edge_rotational_stiffness=edge_rotational_stiffness)
    parts = [plate.stiffness_parts[PARAMETERS[p][0]] for p in params]
    fixed = sum(A for name, A in plate.stiffness_parts.items() if name not in {PARAMETERS[p][0] for p in params})
    initial = np.array(
        [edge_rotational_stiffness if p == "kr" else getattr(props, PARAMETERS[p][1]) for p in params], dtype=float
    )
    count = max(12, len(labels) + 4)
    evaluations = {}

    def model(x):
        key = tuple(np.round(x, 14))
        if key not in evaluations:
            scale = np.exp(x)
            K = fixed + sum(s * A for s, A in zip(scale, parts))
            freq, phi = _paired(plate, K, count, labels)
            lam = (2 * np.pi * freq) ** 2
            dlam = np.stack([np.einsum("ik,ik->k", phi, s * (A @ phi)) for s, A in zip(scale, parts)], axis=1)
            evaluations[key] = (freq, freq[:, None] / (2 * lam[:, None]) * dlam)
        return evaluations[key]

    def residual(x):
        return model(x)[0] / f_meas - 1.0

    def jacobian(x):
        return model(x)[1] / f_meas[:, None]

    lim = np.log(bounds_factor)
    x0 = np.zeros(len(params))
    sol = scipy.optimize.least_squares(
        residual, x0, jac=jacobian, bounds=(-lim, lim), method="trf", x_scale=1.0, xtol=1e-10, ftol=1e-12
    )
    fitted = initial * np.exp(sol.x)
    at_bound = np.isclose(np.abs(sol.x), lim, rtol=1e-6)
    f0, f1 = model(x0)[0], model(sol.x)[0]
    for name, change, bound in zip(params, fitted / initial - 1, at_bound):
        if bound:
            warnings.warn(
                f"parameter {name} stopped at its bound (x{bounds_factor:g}): the fit is constrained", stacklevel=2
            )
        elif abs(change) > PLAUSIBLE_CHANGE and name != "kr":
            warnings.warn(
                f"parameter {name} changed by {change:+.0%}: implausible for a material constant, "
                "the residuals may be absorbing missing physics",
                stacklevel=2,
            )

    new_props = replace(props, **{PARAMETERS[p][1]: v for p, v in zip(params, fitted) if PARAMETERS[p][1]})
    kr = fitted[list(params).index("kr")] if "kr" in params else edge_rotational_stiffness
    frequencies = xr.Dataset(
        {
            "measured": ("target", f_meas, {"units": "Hz"}),
            "initial": ("target", f0, {"units": "Hz"}),
            "fitted": ("target", f1, {"units": "Hz"}),
            "initial_residual": ("target", f0 / f_meas - 1, {"units": "1"}),
            "residual": ("target", f1 / f_meas - 1, {"units": "1"}),
        },
        coords={"target": labels},
        attrs={"mesh": plate.mesh.spec, "pairing": "by (m,n) label"},
    )
    parameters = xr.Dataset(
        {
            "initial": ("parameter", initial),
            "fitted": ("parameter", fitted),
            "change": ("parameter", fitted / initial - 1),
            "at_bound": ("parameter", at_bound),
        },
        coords={"parameter": list(params), "units": ("parameter", [PARAMETERS[p][2] for p in params])},
        attrs={"bounds_factor": bounds_factor},
    )
    return UpdateResult(
        frequencies=frequencies,
        parameters=parameters,
        props=new_props,
        edge_rotational_stiffness=kr,
        success=bool(sol.success),
        iterations=int(sol.nfev),
    )
