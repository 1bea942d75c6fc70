"""How far an expanded shape can be trusted: noise gain, pinned-structure gap, SEREP condition.

* Noise gain: ``sigma_max(M^1/2 T) / sqrt(m_total)`` -- the mass-weighted RMS deflection of
  the expanded field per unit (Euclidean) sensor vector, in the worst direction.  It is
  dimensionless and does not grow with the mesh (the raw |T| mixes metres and radians).
  m_total is the translational mass of the model's UZ DOFs.
* Pinned structure: the model with every sensor reading held at zero (C phi = 0).  EMS is
  singular at its frequencies.  A pinned mode the sensors *couple to* has a nonzero
  reaction at the sensors; one with zero reaction is also a free mode with nodes at every
  sensor and makes EMS singular only at that exact frequency, without amplifying noise.
  Point constraints have no limit in Mindlin theory (the pinned frequencies drift with
  mesh refinement), so the spectrum is per layout *and* mesh.
* Thresholds below come from the study of
  :func:`hcdamp.validation.studies.expansion_stability.threshold_study` (built-in 56x52 plate
  perturbed from nominal -- G_xz -15%, G_yz +10%, densities +5% --, 13 sensors (off-node
  but for 5 of the default layout),
  2% noise, 12 layouts (4 structured, 8 random): 48 EMS/static cases and 396 SEREP bases;
  committed in tests/expansion/data/ and checked by tests/expansion/test_thresholds.py).
  The pinned gap dominates: model error (the test structure is not the FE model) is
  amplified like 1/gap; every EMS MAC < 0.97 had |gap| <= 8.7%, every |gap| >= 10% gave
  MAC >= 0.995.  The noise gain bound is the noise model, not the study (the gap alone
  flags every MAC < 0.9 there; the largest gain of a healthy case was 0.83): a healthy
  expansion has signal gain ~0.3 (|phi|_M / (sqrt(m_total) |phi_m|)), so 2% noise in the
  worst direction with gain g perturbs the shape by ~0.07 g of its norm; g = 3 then costs
  ~0.03 of MAC.  Static: every f / f_pinned,1 <= 0.41 gave MAC >= 0.99, the first MAC < 0.97
  came at 0.95.  SEREP: every basis with cond_2(C Phi) < 10 (and fewer modes than sensors)
  gave MAC >= 0.974; the smallest cond_2 with a MAC < 0.97 was 12.8 (0.93 at 10-20,
  0.74 at 20-50).  The aliasing study below (5% noise, larger model error) lowers the limit
  to 5: random bases were good in 93% of the cases with cond_2 <= 5, 66% in (5, 10]; every
  own-basis SEREP result with MAC < 0.97 off the aliased layouts had cond_2 5.2-8.7.
* Spatial aliasing (few sensors, more modes than they separate): the study of
  :func:`hcdamp.validation.studies.expansion_aliasing.aliasing_study` (built-in 57x53 plate; two
  truths with core shear +30/-15% and -15/+30%, densities +8%, a soft patch; 7, 9 and 11
  sensors in five layout families, 21 layouts; 8 modes; 5% noise: 336 cases and 3024 SEREP
  bases; committed in tests/expansion/data/aliasing_*.csv, checked by
  tests/expansion/test_aliasing.py).  The sensor auto-MAC of a mode with the other FE modes
  within the pairing window is bimodal there: <= 0.45 on every default-subset, grid, cross and
  random layout, >= 0.9996 on the diagonal ones, and every failed pairing (14, all diagonal)
  had >= 0.9996.  Any MAX_SENSOR_AUTOMAC in (0.46, 0.9996) gives the same rates; 0.9 is set
  from the noise model: two modes at auto-MAC 0.9 differ at the sensors by ~0.3 of their norm
  (sqrt(1 - 0.9)), against a measured shape perturbed by ~0.05-0.1 of its norm by 5% noise
  and model error, so the pairing by sensor MAC is still reliable below it.  MIN_PAIRED_MAC:
  every forced SEREP result with MAC >= 0.97 had >= 0.923 with its paired FE mode; 0.8 leaves
  room for larger model errors (the check's power is in "looks like another FE mode").
"""

import numpy as np
import xarray as xr

from hcdamp.expansion.femodes import eigs_below

# Thresholds (the study in the module doc; tests/expansion/test_thresholds.py)
MAX_NOISE_GAIN = 3.0  # worst-direction 2% noise then costs ~0.03 of MAC (module doc)
MIN_PINNED_GAP = 0.10  # every EMS MAC < 0.97 of the study had |gap| <= 8.7%; |gap| >= 10%: MAC >= 0.995
MAX_STATIC_RATIO = 0.5  # study: f / f_pinned,1 <= 0.41 gave MAC >= 0.99, the first MAC < 0.97 at 0.95
MAX_SEREP_CONDITION = 5.0  # 13 sensors: < 10 all good; 7-11 sensors, 5% noise: own bases in (5, 9.5] gave 0.835-0.970
COUPLING_FLOOR = 1e-6  # relative reaction below this: the pinned mode is also a free mode
# Spatial aliasing (module doc; docs/notes/2026-12-19-expansion-aliasing.md)
MAX_SENSOR_AUTOMAC = 0.9  # study: in-window auto-MAC <= 0.45 or >= 0.9996; every failed pairing >= 0.9996
MIN_PAIRED_MAC = 0.8  # study: every right SEREP result (MAC >= 0.97) had >= 0.923 with its paired FE mode


def total_mass(model):
    """Translational mass of the model's UZ DOFs, kg (1^T M_zz 1)."""
    uz = model.dofs["component"].values == "UZ"
    return float(model.M[uz][:, uz].sum())


def noise_gain(T, M, m_total):
    """Mass-weighted noise gain sigma_max(M^1/2 T) / sqrt(m_total), dimensionless.

    Parameters
    ----------
    T : numpy.ndarray
        (n_dofs, n_sensors) transfer matrix, phi = T phi_m.
    M : scipy.sparse matrix
        (n_dofs, n_dofs) mass.
    m_total : float
        Reference mass, kg.
    """
    TMT = T.T @ (M @ T)
    return float(np.sqrt(max(np.linalg.eigvalsh((TMT + TMT.T) / 2)[-1], 0.0) / m_total))


def pinned_modes(model, elim, fmax_hz):
    """Frequencies of the sensor-pinned structure below `fmax_hz`, and whether the sensors couple.

    Parameters
    ----------
    model : data.femodel.FEModel
    elim : expansion.constraint.Elimination
        The same model with the sensor constraint eliminated.
    fmax_hz : float

    Returns
    -------
    xarray.Dataset
        Over ``pinned``: ``frequency`` (Hz), ``coupling`` (relative reaction
        |(K - lambda M) phi| / |lambda M phi|, 1), ``coupled`` (bool).
    """
    freq, psi = eigs_below(elim.K_r, elim.M_r, fmax_hz)
    phi = elim.Q @ psi
    lam = (2 * np.pi * freq) ** 2
    Mphi = model.M @ phi
    resid = model.K @ phi - Mphi * lam
    coupling = np.linalg.norm(resid, axis=0) / np.maximum(np.linalg.norm(Mphi, axis=0) * lam, 1e-300)
    return xr.Dataset(
        {
            "frequency": ("pinned", freq, {"units": "Hz"}),
            "coupling": ("pinned", coupling, {"units": "1"}),
            "coupled": ("pinned", coupling > COUPLING_FLOOR),
        },
        coords={"pinned": np.arange(1, freq.size + 1)},
        attrs={"n_dofs": model.K.shape[0], "mesh": str(model.meta.get("mesh", ""))},
    )


def pinned_gap(frequency_hz, pinned):
    """Signed relative gap (f_pinned - f) / f to the nearest coupled pinned frequency, per mode.

    NaN where no coupled pinned mode was computed.
    """
    fp = pinned["frequency"].values[pinned["coupled"].values]
    f = np.asarray(frequency_hz, dtype=float)
    if fp.size == 0:
        return np.full(f.size, np.nan)
    d = (fp[None, :] - f[:, None]) / f[:, None]
    return d[np.arange(f.size), np.argmin(np.abs(d), axis=1)]


def ems_warning(gain, gap):
    """Warning sentence for an EMS result, or "" if healthy."""
    issues = []
    if np.isfinite(gap) and abs(gap) < MIN_PINNED_GAP:
        issues.append(f"the frequency is {100 * gap:+.1f}% from a pinned-structure frequency (< {100 * MIN_PINNED_GAP:.0f}%)")
    if gain > MAX_NOISE_GAIN:
        issues.append(f"the noise gain is {gain:.3g} (> {MAX_NOISE_GAIN:g})")
    return ("EMS cannot be trusted: " + " and ".join(issues) + ".") if issues else ""


def static_warning(frequency_hz, pinned, gain):
    """Warning sentence for a static expansion, or "" if healthy."""
    fp = pinned["frequency"].values[pinned["coupled"].values]
    ratio = frequency_hz / fp[0] if fp.size else 0.0
    issues = []
    if ratio > MAX_STATIC_RATIO:
        issues.append(f"the mode is at {ratio:.2f} x the first pinned frequency {fp[0]:.4g} Hz (inertia neglected)")
    if gain > MAX_NOISE_GAIN:
        issues.append(f"the noise gain is {gain:.3g} (> {MAX_NOISE_GAIN:g})")
    return ("static expansion cannot be trusted: " + " and ".join(issues) + ".") if issues else ""


def serep_warning(condition, n_basis, n_sensors):
    """Warning sentence for a SEREP result, or "" if healthy."""
    issues = []
    if n_basis >= n_sensors:
        issues.append(f"the basis has {n_basis} modes for {n_sensors} sensors (no redundancy: the fit follows the noise)")
    if not condition <= MAX_SEREP_CONDITION:
        issues.append(f"the basis condition number is {condition:.3g} (> {MAX_SEREP_CONDITION:g})")
    return ("SEREP cannot be trusted: " + " and ".join(issues) + ".") if issues else ""


def aliasing_warning(frequency_hz, alias_mac, partner_hz, ambiguous):
    """Sentence for a mode whose paired FE mode has an aliased partner inside the pairing window, or ""."""
    if not ambiguous:
        return ""
    return (f"the FE mode paired with {frequency_hz:.1f} Hz and the FE mode at {partner_hz:.1f} Hz are "
            f"indistinguishable at the sensors (auto-MAC {alias_mac:.3f} > {MAX_SENSOR_AUTOMAC:g}) and both lie "
            f"near the measured frequency: SEREP cannot tell which mode was measured")


def basis_aliasing_warning(alias_mac, hz_a, hz_b):
    """Sentence for a SEREP basis holding two modes alike at the sensors, or ""."""
    if not alias_mac > MAX_SENSOR_AUTOMAC:
        return ""
    return (f"the basis holds FE modes {hz_a:.1f} and {hz_b:.1f} Hz that are indistinguishable at the sensors "
            f"(auto-MAC {alias_mac:.3f} > {MAX_SENSOR_AUTOMAC:g})")


def shape_warning(paired_mac, paired_hz, best_hz, best_mac):
    """Sentence for an expanded shape that is not its paired FE mode, or "".

    Parameters
    ----------
    paired_mac : float
        Full-field MAC with the paired FE mode (NaN: no FE mode in the pairing window).
    paired_hz, best_hz : float
        Frequencies of the paired FE mode and of the FE mode most like the result, Hz.
    best_mac : float
    """
    if not np.isfinite(paired_mac):
        return "no FE mode lies within the pairing window of the measured frequency"
    if best_hz != paired_hz and best_mac > paired_mac:
        return (f"the expanded shape looks like the FE mode at {best_hz:.1f} Hz (MAC {best_mac:.2f}), not the "
                f"paired FE mode at {paired_hz:.1f} Hz (MAC {paired_mac:.2f})")
    if paired_mac < MIN_PAIRED_MAC:
        return (f"the expanded shape resembles the paired FE mode at {paired_hz:.1f} Hz only by MAC "
                f"{paired_mac:.2f} (< {MIN_PAIRED_MAC:g})")
    return ""
