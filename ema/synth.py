"""Exact synthetic test data: a base-excited modal system swept by a linear sine.

The system is the plate of docs/theory.md in modal form.  Each mode ``i`` (undamped
natural frequency Ω_i = 2π f_i, damping ratio ζ_i) obeys

    q̈_i + 2 ζ_i Ω_i q̇_i + Ω_i² q_i = −Γ_i z̈_b(t),

and the absolute acceleration of channel ``c`` is ``a_c = z̈_b + Σ_i φ_ic q̈_i``.  In the
frequency domain that is the transmissibility

    T_c(ω) = 1 + Σ_i A_ic ω² / (Ω_i² − ω² + 2i ζ_i Ω_i ω),   A_ic = φ_ic Γ_i.

Time integration is exact to round-off: each mode is diagonalised into one complex
first-order filter ż = λ z + u (λ = −ζΩ + iΩ√(1−ζ²)), whose state is advanced over a
sample step by the exact transition e^{λΔt} plus the convolution integral of the
*analytic* sweep over that step, evaluated by Gauss–Legendre quadrature (8 points
over ≤ 0.08 of the shortest period: error below 1e-15).  No hold assumption is made
on the input, so the sampled response is the exact continuous response sampled.

Default modes are the paper's four excited modes (Table 3) with sin-like shapes
(m, n) = (1,1), (3,1), (1,3), (3,3) at the default sensor layout, scaled so that
the effective-mass fractions Γ²/M are 0.50, 0.084, 0.111, 0.011 (docs/theory.md), plus
six weakly excited antisymmetric modes (imperfect symmetry) at ζ = 0.015.
"""

import numpy as np
import xarray as xr
from scipy.signal import lfilter

from hcdamp.data import load_bare_modes, load_plate, load_sensors
from hcdamp.data.errors import InputError
from hcdamp.data.datasets.frf import make_frf
from hcdamp.data.datasets.recording import make_recording

#: Effective-mass fractions Γ²/M of the four excited modes (docs/theory.md).
PARTICIPATION = (0.50, 0.084, 0.111, 0.011)
#: Half-wave numbers (m along X, n along Y) of the four excited modes.
LABELS = ((1, 1), (3, 1), (1, 3), (3, 3))
#: Antisymmetric modes, invisible to a perfect edge excitation; frequencies are the
#: ANSYS values of Table 4 scaled by the mode-1 test/FE ratio 162.7/164.4.
WEAK_MODES = (((2, 1), 312.8), ((1, 2), 335.9), ((2, 2), 469.6), ((3, 2), 680.3),
              ((2, 3), 710.2), ((4, 1), 837.5))
#: Peak modal constant A of the weak modes (their imperfection coupling).
WEAK_AMPLITUDE = 0.01
#: Damping ratio of every other mode (Table 3's note).
WEAK_DAMPING = 0.015
_GAUSS_POINTS = 8


def _shape(m, n, x, y, length, width):
    """sin-like plate shape of half-wave numbers (m, n), unit peak, at plate-frame x, y (m)."""
    return np.sin(m * np.pi * (np.asarray(x) / length + 0.5)) * np.sin(n * np.pi * (np.asarray(y) / width + 0.5))


def default_modes(sensors=None, weak=True):
    """Return the default modal model at a sensor layout.

    Parameters
    ----------
    sensors : xarray.Dataset, optional
        Sensor layout over ``channel`` with ``x``, ``y`` (m); default :func:`hcdamp.data.load_sensors`.
    weak : bool
        Include the six weakly excited antisymmetric modes.

    Returns
    -------
    xarray.Dataset
        ``frequency(mode)`` (Hz), ``damping_ratio(mode)``, ``modal_constant(mode, channel)``
        (A = φΓ, the coefficient of ω²/(Ω² − ω² + 2iζΩω) in the transmissibility) and
        coord ``label(mode)``.
    """
    sensors = load_sensors() if sensors is None else sensors
    plate = load_plate()
    length, width = plate.length_m, plate.width_m
    table = load_bare_modes()
    x, y = sensors["x"].values, sensors["y"].values
    freqs, zetas, consts, labels = [], [], [], []
    for (m, n), p, f, z in zip(LABELS, PARTICIPATION, table["frequency"].values, table["damping_ratio"].values):
        mean = (2 / (m * np.pi)) * (2 / (n * np.pi)) * np.sin(m * np.pi / 2) ** 2 * np.sin(n * np.pi / 2) ** 2
        # A_c = φ_c Γ = (Γ²/M) ψ_c / <ψ> for a shape ψ of area mean <ψ> (uniform mass).
        freqs.append(f), zetas.append(z), labels.append(f"({m},{n})")
        consts.append(p * _shape(m, n, x, y, length, width) / mean)
    if weak:
        for (m, n), f in WEAK_MODES:
            freqs.append(f), zetas.append(WEAK_DAMPING), labels.append(f"({m},{n})")
            consts.append(WEAK_AMPLITUDE * _shape(m, n, x, y, length, width))
    order = np.argsort(freqs)
    return xr.Dataset(
        {
            "frequency": ("mode", np.asarray(freqs)[order], {"units": "Hz"}),
            "damping_ratio": ("mode", np.asarray(zetas)[order], {"units": "1"}),
            "modal_constant": (("mode", "channel"), np.asarray(consts)[order], {"units": "1"}),
        },
        coords={
            "mode": np.arange(1, len(freqs) + 1),
            "label": ("mode", np.asarray(labels)[order]),
            "channel": sensors["channel"].values,
            "x": ("channel", x, {"units": "m"}),
            "y": ("channel", y, {"units": "m"}),
            "direction": ("channel", sensors["direction"].values),
        },
        attrs={"shapes": "sin-like (m,n) shapes scaled to the clamped-plate participations of docs/theory.md"},
    )


def random_modes(frequency, damping_ratio, n_channels=8, seed=0, scale=0.3):
    """A modal model with the given poles and random (Gaussian) modal constants on a line of sensors.

    For tests and benchmarks that must not hinge on one shape: the constants A_ic ~ N(0, scale²)
    make some modes weak in the sum over channels and strong in a few, as on a real structure.

    Parameters
    ----------
    frequency, damping_ratio : array_like, shape (n_modes,)
        Undamped natural frequencies (Hz) and damping ratios.
    n_channels : int
        Response channels "1Z" ... on a line x = -0.1 ... 0.1 m, y = 0.
    seed : int
        Seed of the modal constants.
    scale : float
        Standard deviation of the modal constants (the transmissibility's 1 is the background).

    Returns
    -------
    xarray.Dataset
        As :func:`default_modes` (labels "m1", "m2", ...).
    """
    f = np.asarray(frequency, dtype=float)
    a = scale * np.random.default_rng(seed).standard_normal((f.size, int(n_channels)))
    return xr.Dataset(
        {
            "frequency": ("mode", f, {"units": "Hz"}),
            "damping_ratio": ("mode", np.asarray(damping_ratio, dtype=float), {"units": "1"}),
            "modal_constant": (("mode", "channel"), a, {"units": "1"}),
        },
        coords={
            "mode": np.arange(1, f.size + 1),
            "label": ("mode", [f"m{i + 1}" for i in range(f.size)]),
            "channel": [f"{i + 1}Z" for i in range(int(n_channels))],
            "x": ("channel", np.linspace(-0.1, 0.1, int(n_channels)), {"units": "m"}),
            "y": ("channel", np.zeros(int(n_channels)), {"units": "m"}),
            "direction": ("channel", ["+Z"] * int(n_channels)),
        },
        attrs={"shapes": f"random Gaussian modal constants, seed {seed}"},
    )


def _check_modes(modes):
    f = np.asarray(modes["frequency"].values, dtype=float)
    z = np.asarray(modes["damping_ratio"].values, dtype=float)
    if not (np.all(np.isfinite(f)) and np.all(f > 0)):
        raise InputError("mode frequencies must be positive and finite")
    if not (np.all(np.isfinite(z)) and np.all(z > 0) and np.all(z < 1)):
        raise InputError("damping ratios must lie in (0, 1) (underdamped modes)")
    return f, z, np.asarray(modes["modal_constant"].values, dtype=float)


def transmissibility(modes, frequency):
    """Analytic absolute-acceleration transmissibility of a modal model.

    Parameters
    ----------
    modes : xarray.Dataset
        As returned by :func:`default_modes`.
    frequency : array_like
        Frequencies (Hz).

    Returns
    -------
    xarray.DataArray
        ``frf(frequency, response, reference)`` complex, reference ``"base"``, units "g/g".
    """
    f, z, a = _check_modes(modes)
    w = 2 * np.pi * np.asarray(frequency, dtype=float)[:, None]
    om = 2 * np.pi * f[None, :]
    g = w**2 / (om**2 - w**2 + 2j * z * om * w)
    t = 1.0 + g @ a
    return xr.DataArray(
        t[:, :, None],
        dims=("frequency", "response", "reference"),
        coords={"frequency": ("frequency", np.asarray(frequency, dtype=float), {"units": "Hz"}),
                "response": modes["channel"].values, "reference": ["base"]},
        name="frf",
        attrs={"units": "g/g", "form": "transmissibility"},
    )


def exact_frf(modes, frequency):
    """The exact transmissibility of a modal model as an FRF Dataset (the FRF contract).

    Parameters
    ----------
    modes : xarray.Dataset
        As returned by :func:`default_modes`.
    frequency : array_like
        Lines (Hz), increasing.

    Returns
    -------
    xarray.Dataset
        :func:`hcdamp.data.datasets.frf.make_frf` with ``estimator="exact"`` (no sampling:
        window "none", no ``fs``), ``function="transmissibility"``, units "g/g",
        coherence 1, response coords ``x``, ``y`` (m) and ``direction`` of the channels.
    """
    t = transmissibility(modes, frequency)
    return make_frf(t.values, t["frequency"].values, [str(c) for c in modes["channel"].values], ["base"],
                    function="transmissibility", units="g/g", estimator="exact",
                    coherence=np.ones(t.shape[:2]),
                    response_coords={"x": (modes["x"].values, {"units": "m"}),
                                     "y": (modes["y"].values, {"units": "m"}),
                                     "direction": [str(d) for d in modes["direction"].values]},
                    source="ema.synth")


def sweep_phase(t, f0, f1, duration):
    """Phase (rad) of a linear sweep from `f0` to `f1` Hz over `duration` s, at times `t` (s)."""
    return 2 * np.pi * (f0 * t + 0.5 * (f1 - f0) / duration * t**2)


def simulate_sweep(
    modes=None,
    *,
    fs=12800.0,
    duration=100.0,
    f0=10.0,
    f1=1000.0,
    amplitude=0.5,
    noise=0.01,
    seed=0,
):
    """Exact response of a base-excited modal system to a linear sine sweep.

    Parameters
    ----------
    modes : xarray.Dataset, optional
        Modal model (:func:`default_modes`); default the paper's plate at the default layout.
    fs : float
        Sampling rate (Hz).
    duration : float
        Sweep duration (s); the sweep runs from `f0` to `f1` Hz, linearly.
    f0, f1 : float
        Start and end frequencies (Hz).
    amplitude : float
        Base acceleration amplitude (g).
    noise : float
        Additive Gaussian white noise, standard deviation as a fraction of each channel's RMS.
    seed : int
        Noise seed.

    Returns
    -------
    xarray.Dataset
        The recording schema: ``accel(channel, time)`` float32 in g for the response channels
        and ``"base"`` (``is_reference``), attrs ``fs`` and ``excitation``.
    """
    modes = default_modes() if modes is None else modes
    f, z, a = _check_modes(modes)
    if not (0 < f0 < f1 < fs / 2):
        raise InputError(f"sweep {f0}-{f1} Hz must lie inside (0, fs/2 = {fs / 2} Hz)")
    if duration <= 0 or amplitude <= 0 or noise < 0:
        raise InputError("duration and amplitude must be positive and noise non-negative")
    n = int(round(duration * fs))
    dt = 1.0 / fs
    t = np.arange(n) * dt
    om = 2 * np.pi * f
    lam = -z * om + 1j * om * np.sqrt(1 - z**2)
    # Gauss-Legendre nodes s_g in (0, dt): v_k = ∫_0^dt e^{λ(dt-s)} u(t_k+s) ds.
    xg, wg = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
    s = 0.5 * dt * (xg + 1)
    wg = 0.5 * dt * wg
    kernel = wg[:, None] * np.exp(lam[None, :] * (dt - s[:, None]))  # (gauss, mode)
    u_nodes = amplitude * np.sin(sweep_phase(t[:, None] + s[None, :], f0, f1, duration))  # (time, gauss)
    u = amplitude * np.sin(sweep_phase(t, f0, f1, duration))
    resp = u[:, None] * (1.0 - a.sum(axis=0))[None, :]
    # q̃ = 2 Re(R z) with R = -1/(λ - λ*) responds to -u (unit Γ); q̃̈ = 2 Re(R λ² z) - u,
    # and a_c = u + Σ_i A_ic q̃̈_i (the -u terms are folded into `resp` above).
    r_unit = -1.0 / (lam - np.conj(lam))
    for i in range(len(f)):
        v = u_nodes @ kernel[:, i]
        state = lfilter([0.0, 1.0], [1.0, -np.exp(lam[i] * dt)], v)  # z_{k+1} = e^{λΔt} z_k + v_k
        resp += np.outer(2 * np.real(state * (r_unit[i] * lam[i] ** 2)), a[i])
    signals = np.concatenate([resp.T, u[None, :]], axis=0)
    rng = np.random.default_rng(seed)
    rms = np.sqrt(np.mean(signals**2, axis=1, keepdims=True))
    signals = signals + noise * rms * rng.standard_normal(signals.shape)
    channels = [str(c) for c in modes["channel"].values] + ["base"]
    nan = np.array([np.nan])
    return make_recording(
        signals.astype(np.float32),
        channels,
        fs=fs,
        unit="g",
        x=np.concatenate([modes["x"].values, nan]),
        y=np.concatenate([modes["y"].values, nan]),
        direction="+Z",
        is_reference=[False] * modes.sizes["channel"] + [True],
        excitation=f"linear sine sweep {f0:g}-{f1:g} Hz over {duration:g} s, {amplitude:g} g (ema.synth, exact)",
        source="ema.synth",
    )
