"""Regression tests for failures other areas hit: heavy damping (ζ up to 0.15), the L1
coupled-simulator FRFs, degenerate lines.  Every failure must be a per-mode warning or an
InputError, never an exception from inside an estimator and never a silent wrong number.
"""

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.ema import circlefit, halfpower, lsfd, modal, synth
from hcdamp.ema.frf import estimate_frf

#: Damping tolerance per method where it does not warn (issue 3's targets), and the frequency tolerance.
TOL = {"lscf": 0.02, "circle": 0.02, "half-power": 0.03}
#: Frequency tolerance of the SDOF methods and of LSCF on a band narrower than EXTENDED_MIN_WIDTH ζf.
FTOL = 1e-3
#: LSCF's frequency tolerance (issue 3's 0.05%) on bands at least lsfd.EXTENDED_MIN_WIDTH ζf wide.  It was +0.055%
#: at ζ = 0.15 in 100-300 Hz: the classical residual terms (1, f²) miss the heavily damped 541/601 Hz modes
#: above the band; the extended terms (ema.lsfd.EXTENDED_POWERS) remove that bias.
LSCF_FTOL = 5e-4


def _check_honest(md, method, true_f, true_z):
    """Each true mode's nearest reported mode warns, or meets TOL[method] in ζ and FTOL in f."""
    for f0, z0 in zip(true_f, true_z):
        i = int(np.argmin(np.abs(md["frequency"].values - f0)))
        f, z, w = md["frequency"].values[i], md["damping_ratio"].values[i], str(md["warning"].values[i])
        if not w:
            assert abs(f / f0 - 1) < FTOL, f"{method}: silent wrong frequency at {f0} Hz: {f}"
            assert abs(z / z0 - 1) < TOL[method], f"{method}: silent wrong damping at {f0} Hz: {z} vs {z0}"

#: Heavily damped variant of the default modes: (1,1) at ζ 0.15, the (3,1)/(1,3) pair at 0.05/0.10.
HEAVY = {"(1,1)": 0.15, "(3,1)": 0.05, "(1,3)": 0.10}


def _sdof(f, fn, zeta, a=1.0):
    """Acceleration FRF A ω²/(Ω² − ω² + 2iζΩω) of one mode (exact)."""
    w, om = 2 * np.pi * f, 2 * np.pi * fn
    return a * w**2 / (om**2 - w**2 + 2j * zeta * om * w)


@pytest.fixture(scope="module")
def heavy(rng_seed):
    """Exact 40 s sweep of the heavily damped modes, 1% noise, Hann 0.5 Hz, 2/3 overlap."""
    m = synth.default_modes(weak=False).copy(deep=True)
    for label, z in HEAVY.items():
        m["damping_ratio"].values[list(m["label"].values).index(label)] = z
    frf = estimate_frf(synth.simulate_sweep(m, duration=40.0, noise=0.01, seed=rng_seed(3)), band=(100.0, 1000.0))
    return m, frf


@pytest.fixture(scope="module")
def l1():
    """L1 surrogate transmissibilities of the paper's scene (mode (1,1) at ζ ≈ 0.15)."""
    from hcdamp.dem.coupling.harmonic import solve_scene  # validation-level data only used as input here
    from hcdamp.dem.coupling.scene import load_scene

    return solve_scene(load_scene())


# ---- 1. half-power: no IndexError, only reasons ---------------------------------------------------------

@pytest.mark.parametrize("band, fn0, zeta0, column", [
    ((825.5, 835.5), 832.5743493970684, 0.001, 5),  # was IndexError "index 2 is out of bounds ... size 2"
    ((686.0, 933.0), 688.2898988341749, 0.001, 5),  # was IndexError "index 0 is out of bounds ... size 0"
    ((603.0, 707.0), 621.9149051899121, 0.01, 0),
    ((193.0, 208.5), 194.2395782083078, 0.001, 0),
])
def test_halfpower_on_l1_never_raises(l1, band, fn0, zeta0, column):
    frf = l1[0]["frf"].transpose("frequency", "response", "reference")
    f = frf["frequency"].values
    sel = (f >= band[0]) & (f <= band[1])
    h = frf.values[sel, column, 0] - 1.0
    with np.errstate(all="raise"):  # no NaN from sqrt of a negative bandwidth either
        fn, zeta, reasons = halfpower.estimate(h, f[sel], fn0, zeta0)
    assert np.isfinite(zeta).all() != bool(reasons), "an estimate is either a number or carries a reason"


def test_halfpower_sdof_exact_and_unresolved_peak_is_a_reason():
    f = np.arange(100.0, 250.0, 0.5)
    fn, zeta, reasons = halfpower.estimate(_sdof(f, 160.0, 0.15), f, 160.0, 0.01)  # start far too narrow
    assert not reasons and abs(zeta[0] / 0.15 - 1) < 1e-3 and abs(fn[0] / 160.0 - 1) < 1e-4
    # a mode far narrower than a line, next to the band edge: the peak is not resolved
    f = np.arange(100.0, 150.51, 0.5)
    fn, zeta, reasons = halfpower.estimate(_sdof(f, 150.2, 0.0005), f, 150.2, 0.001)
    assert np.isnan(zeta).all() and reasons
    with pytest.raises(InputError):
        halfpower.estimate(np.full(f.size, np.nan), f, 150.0, 0.01)
    with pytest.raises(InputError):
        halfpower.estimate(_sdof(f, 150.2, 0.01), f, 150.0, -0.01)


# ---- 2. circle fit: a degenerate column must not stop the others ----------------------------------------

def test_circlefit_degenerate_columns_are_reasons_not_linalg_errors():
    f = np.arange(100.0, 200.01, 0.5)
    h = np.stack([_sdof(f, 150.0, 0.02), np.zeros_like(f, complex), 1e-12 * np.exp(1j * f)], axis=1)
    fn, zeta, reasons = circlefit.estimate(h, f, 150.0, 0.02)
    assert abs(fn[0] / 150.0 - 1) < 1e-6 and abs(zeta[0] / 0.02 - 1) < 1e-4
    assert np.isnan(zeta[1:]).all() and reasons
    # a start far from any resonance with too narrow a damping (was LinAlgError: Singular matrix)
    fn, zeta, reasons = circlefit.estimate(h, f, 121.3, 0.001)
    assert np.isnan(zeta).all() == bool(reasons)
    with pytest.raises(InputError):
        circlefit.estimate(h, f, 150.0, 0.0)


def test_circle_tradeoff_case_from_issue(rng_seed):
    """Δf = 0.25 Hz, overlap 2/3, 40 s sweep, 2% noise (the reported LinAlgError) runs and finds all modes."""
    from hcdamp.validation.studies.tradeoff import ema_tradeoff

    out = ema_tradeoff([0.25], [2 / 3], ("circle",), duration_s=40, noise=0.02, seed=rng_seed(0))
    assert int(out["found"].values[0]) == 4 and float(out["damping_error"].values[0]) < 0.02


# ---- 3. heavy damping: every method right or warned; LSCF right -----------------------------------------

@pytest.mark.parametrize("method", ["lscf", "half-power", "circle"])
@pytest.mark.parametrize("band, labels", [((100.0, 300.0), ["(1,1)"]), ((450.0, 700.0), ["(3,1)", "(1,3)"])])
def test_heavy_damping_honest(heavy, method, band, labels):
    m, frf = heavy
    i = [list(m["label"].values).index(lab) for lab in labels]
    md = modal.identify(frf, method, band, n_bootstrap=10)
    _check_honest(md, method, m["frequency"].values[i], m["damping_ratio"].values[i])


@pytest.mark.parametrize("band", [(100.0, 300.0), (120.0, 220.0), (130.0, 200.0), (150.0, 175.0), (450.0, 700.0)])
def test_lscf_heavy_damping_within_2_percent(heavy, band):
    """ζ within 2% on every band; f within 0.05% where the band is >= 4 ζf wide, else 0.1% and warned."""
    m, frf = heavy
    md = modal.identify(frf, "lscf", band)
    inside = (m["frequency"].values > band[0]) & (m["frequency"].values < band[1])
    for f0, z0 in zip(m["frequency"].values[inside], m["damping_ratio"].values[inside]):
        k = np.argmin(np.abs(md["frequency"].values - f0))
        wide = band[1] - band[0] >= lsfd.EXTENDED_MIN_WIDTH * z0 * f0
        assert abs(md["frequency"].values[k] / f0 - 1) < (LSCF_FTOL if wide else FTOL), (f0, md["frequency"].values[k])
        assert wide or md["warning"].values[k], "a band narrower than the mode must warn"
        assert abs(md["damping_ratio"].values[k] / z0 - 1) < 0.02, (f0, md["damping_ratio"].values[k], z0)


@pytest.mark.parametrize("method", ["lscf", "half-power", "circle"])
@pytest.mark.parametrize("band", [(100.0, 300.0), (120.0, 200.0), (100.0, 1000.0), (450.0, 650.0)])
def test_l1_heavy_damping_answers_or_warns(l1, method, band):
    """The L1 FRFs are amplitude-dependent (no exact linear modes): a result within the method's
    tolerance of the L1 equivalent modes, or a warning, or an InputError; never an exception from inside."""
    frf, modes = l1
    try:
        md = modal.identify(frf, method, band, n_bootstrap=10)
    except InputError:
        return
    assert not any("not corrected" in str(w) for w in md["warning"].values), "window 'none' is an exact FRF"
    inside = (modes["frequency"].values > band[0]) & (modes["frequency"].values < band[1])
    _check_honest(md, method, modes["frequency"].values[inside], modes["damping_ratio"].values[inside])


# ---- 4. the stabilization diagram is the one identify selects from --------------------------------------

def test_stabilization_diagram_is_public_and_shared(heavy):
    from hcdamp.validation.pipeline import stabilization_diagram

    _, frf = heavy
    diag = modal.stabilization_diagram(frf, (450.0, 700.0), max_order=40)
    assert diag.sizes["pole"] > 0 and diag["stable"].any()
    again = stabilization_diagram(frf, (450.0, 700.0), 40)
    np.testing.assert_array_equal(again["frequency"].values, diag["frequency"].values)
    md = modal.identify(frf, "lscf", (450.0, 700.0), max_order=40)
    stable = diag["frequency"].values[diag["stable"].values]
    for fn in md["frequency"].values:  # each identified mode sits on a column of stable poles
        assert np.min(np.abs(stable / fn - 1)) < 0.005
    with pytest.raises(InputError):
        modal.stabilization_diagram(frf, (50.0, 700.0))
