"""Each estimator on exact (analytic) data: exact answers, to round-off or a stated tolerance."""

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.ema import circlefit, halfpower, lscf, lsfd, mac, peaks, resolution, stabilization, synth

F = np.arange(120.0, 1000.0 + 1e-9, 0.5)


@pytest.fixture(scope="module")
def exact(modes):
    return synth.transmissibility(modes, F).values  # (F, 13, 1)


def test_hann_kernel_variance_is_df2_over_3():
    assert resolution.kernel_variance("hann", 25600, 12800.0) == pytest.approx(0.5**2 / 3, rel=1e-6)
    assert resolution.kernel_variance("boxcar", 25600, 12800.0) is None  # no second-order correction exists


def test_sharpen_undoes_hann_smoothing_of_a_resonance():
    """Convolve an SDOF FRF with the exact Hann power kernel; sharpening restores it to < 0.1%."""
    fine = np.arange(100.0, 230.0, 0.5 / 64)
    g = lsfd.modal_basis(fine, [162.7], [0.0227])[:, 0]
    n = 64 * 64  # kernel on the fine grid: |W(f)|² of a Hann window of length 1/Δf
    w = np.hanning(n * 2)  # long Hann ~ continuous
    spec = np.abs(np.fft.fftshift(np.fft.fft(w, 2 * n * 64))) ** 2
    freq = np.fft.fftshift(np.fft.fftfreq(2 * n * 64, d=1.0 / (2 * n)))  # in units of Δf
    keep = np.abs(freq) <= 12
    kf, kv = freq[keep] * 0.5, spec[keep] / spec[keep].sum()
    step = fine[1] - fine[0]
    kernel = np.interp(np.arange(-6, 6 + 1e-9, step), kf, kv)
    kernel /= kernel.sum()
    smooth = np.convolve(g, kernel, mode="same")
    lines = slice(1000, len(fine) - 1000, 64)
    f_l, s_l, g_l = fine[lines], smooth[lines], g[lines]
    fixed = resolution.sharpen(s_l, f_l, 0.5**2 / 3)
    peak = np.abs(g_l).max()
    assert np.max(np.abs(s_l - g_l)) / peak > 0.004  # the bias is there ...
    assert np.max(np.abs(fixed - g_l)[1:-1]) / peak < 1e-3  # ... and removed


@pytest.mark.parametrize("ratio", [0.1, 0.25, 0.4])
def test_halfpower_resolution_correction(ratio):
    """DESIGN: ζ_m = ζ(1 + (2/3)(Δf/ζf)²) inverted (exactly) up to Δf/(ζf) = 0.4."""
    fn, zeta = 500.0, 0.01
    df = ratio * zeta * fn
    variance = df**2 / 3
    zeta_m = zeta * (1 + 2 * variance / (zeta * fn) ** 2)
    assert halfpower.correct_resolution(zeta_m, fn, variance) == pytest.approx(zeta, rel=1e-12)


def test_halfpower_refuses_an_uninvertible_bias():
    assert np.isnan(halfpower.correct_resolution(0.01, 500.0, (0.8 * 0.01 * 500.0) ** 2 / 3))


@pytest.mark.parametrize("zeta", [0.005, 0.02, 0.1])
def test_halfpower_exact_on_sdof(zeta):
    h = lsfd.modal_basis(F, [541.4], [zeta])[:, 0] * 0.3
    (fn,), (z,), why = halfpower.estimate(h, F, 541.4, zeta)
    assert why == []
    assert fn == pytest.approx(541.4, rel=1e-5)
    assert z == pytest.approx(zeta, rel=2e-3)


def test_halfpower_reports_a_missing_crossing():
    h = lsfd.modal_basis(F, [125.0], [0.05])[:, 0]  # lower -3 dB point below the band
    (fn,), (z,), why = halfpower.estimate(h, F, 125.0, 0.05)
    assert np.isnan(z) and "band" in why[0]


@pytest.mark.parametrize("zeta", [0.005, 0.02, 0.1])
def test_circle_fit_exact_on_sdof(zeta):
    """Exact data: the answer to round-off.  Tolerance derived from the conditioning: the
    Gauss-Newton angle fit solves normal equations of a Jacobian (in relative Omega, zeta)
    with condition <= 623 over these cases (23-469 lines), so round-off moves the estimates
    by <= cond^2 eps ~ 1e-10 on any IEEE-754 CPU or BLAS; the circle itself is fitted to
    centred, unit-RMS points (condition < 2).  rtol 1e-9 is ten times that bound and still
    catches the 1.1e-8 bias an unscaled Kasa fit of a 100x smaller circle had at zeta 0.1
    (bench_portable.py circle: 4-ulp input noise moves the estimates by <= 2e-14)."""
    h = lsfd.modal_basis(F, [601.3], [zeta]) * np.array([-0.2 + 0.05j, 1.0, 0.01j])
    fn, z, why = circlefit.estimate(h, F, 600.0, zeta * 1.3)
    assert why == []
    np.testing.assert_allclose(fn, 601.3, rtol=1e-9, atol=0)
    np.testing.assert_allclose(z, zeta, rtol=1e-9, atol=0)


def test_lsfd_recovers_modal_constants(modes, exact):
    a, res, model = lsfd.fit(exact, F, modes["frequency"].values, modes["damping_ratio"].values)
    assert np.allclose(a[:, :, 0].real, modes["modal_constant"].values, atol=1e-9)
    assert np.max(np.abs(model - exact)) < 1e-9


def test_lscf_exact_poles_all_ten_modes(modes, exact):
    """The z-domain model only approximates the s-domain one; at order 60 the poles agree to 1e-5."""
    orders = lscf.poles_all_orders(exact, F, 60)
    diag = stabilization.diagram(orders, (F[0], F[-1]))
    sel = stabilization.select(diag)
    assert sel.sizes["mode"] == modes.sizes["mode"]
    assert np.allclose(sel["frequency"], modes["frequency"], rtol=1e-5)
    assert np.allclose(sel["damping_ratio"], modes["damping_ratio"], rtol=1e-4)
    # shapes from the LSCF numerator agree with the true modal constants
    assert np.all(np.diag(mac.mac(sel["shape"].values.T, modes["modal_constant"].values.T)) > 0.999)


def test_lscf_poly_reference():
    """Two references (a symmetric accelerance of a 3-DOF modal model): exact poles."""
    fn, zeta = np.array([200.0, 420.0, 700.0]), np.array([0.01, 0.02, 0.015])
    phi = np.array([[1.0, 0.5, 0.2], [0.7, -0.8, 0.6], [0.3, 0.9, -1.0], [-0.5, 0.4, 0.8]])
    g = lsfd.modal_basis(F, fn, zeta)
    h = -np.einsum("fr,or,ir->foi", g, phi, phi[:2])
    orders = lscf.poles_all_orders(h, F, 24)
    f_all, z_all = lscf.pole_frequency_damping(orders[-1]["poles"])
    for f0, z0 in zip(fn, zeta):
        k = np.argmin(np.abs(f_all - f0))
        assert f_all[k] == pytest.approx(f0, rel=1e-5) and z_all[k] == pytest.approx(z0, rel=1e-3)


def test_lscf_order_too_high_is_input_error(exact):
    with pytest.raises(InputError):
        lscf.poles_all_orders(exact[:30], F[:30], 60)


def test_peaks_find_the_four_excited_modes(exact):
    """Indicator peaks sit within 1 Hz of the natural frequencies (ω² numerator, neighbours)."""
    idx = peaks.pick(exact, F, background=1.0, min_prominence_db=6)
    assert np.allclose(F[idx], [162.7, 541.4, 601.3, 884.5], atol=1.0)
    cm = peaks.pick(exact, F, indicator="cmif", background=1.0, min_prominence_db=6)
    assert np.allclose(F[cm], [162.7, 541.4, 601.3, 884.5], atol=1.0)


def test_mac_comac_pairing(rng_seed):
    rng = np.random.default_rng(rng_seed(0))
    a = rng.standard_normal((13, 4))
    b = a[:, [2, 0, 3, 1]] * np.array([2.0, -1.0, 0.5j, 3.0])
    m = mac.mac(a, b)
    assert np.allclose(np.sort(m.max(axis=1)), 1.0)
    assert np.array_equal(mac.pair(m), [[0, 1], [1, 3], [2, 0], [3, 2]])
    assert np.allclose(mac.comac(a, b), 1.0)
    assert np.allclose(np.diag(mac.automac(a)), 1.0)
    bad = b.copy()
    bad[5] = rng.standard_normal(4)  # one corrupted sensor
    c = mac.comac(a, bad)
    assert np.argmin(c) == 5 and c[5] < 0.9
    with pytest.raises(InputError):
        mac.mac(a, b[:5])


def test_extended_residual_terms_remove_the_out_of_band_bias():
    """Exact FRF of a ζ = 0.15 mode at 162.7 Hz in 100-300 Hz, heavily damped strong modes at 541/601 Hz above:
    the classical terms (1, f²) bias the refined pole (> 0.03% in f, > 0.1% in ζ); the extended ones
    (chosen automatically here) leave < 0.002% in f, < 0.01% in ζ."""
    m = synth.default_modes(weak=False).copy(deep=True)
    m["damping_ratio"].values[:3] = [0.15, 0.05, 0.10]
    f = np.arange(100.0, 300.0 + 1e-9, 0.5)
    h = synth.transmissibility(m, f).values
    start = ([162.0], [0.14])
    classical = lsfd.refine(h, f, *start, residuals=lsfd.RESIDUAL_POWERS)
    extended = lsfd.refine(h, f, *start, residuals=lsfd.EXTENDED_POWERS)
    assert abs(classical["frequency"][0] / 162.7 - 1) > 3e-4 and abs(classical["damping_ratio"][0] / 0.15 - 1) > 1e-3
    assert abs(extended["frequency"][0] / 162.7 - 1) < 2e-5 and abs(extended["damping_ratio"][0] / 0.15 - 1) < 1e-4
    assert lsfd.choose_residuals(h, f, classical["frequency"], classical["damping_ratio"]) == lsfd.EXTENDED_POWERS
    # a band only 2.9 zeta*f wide keeps the classical pair (the extra terms would trade off with the mode)
    narrow = (f >= 130.0) & (f <= 200.0)
    assert lsfd.choose_residuals(h[narrow], f[narrow], [162.7], [0.15]) == lsfd.RESIDUAL_POWERS
