"""Expansion with few sensors and more modes than the sensors can separate (spatial aliasing).

The study behind :data:`hcdamp.expansion.diagnostics.MAX_SENSOR_AUTOMAC` and
:data:`~hcdamp.expansion.diagnostics.MIN_PAIRED_MAC`, extending
:func:`hcdamp.validation.studies.expansion_stability.threshold_study` (13 sensors, 4 modes) to 7-11
sensors and eight modes: the four centre-antinode modes and (2,1), (1,2), (2,2), (3,2).

Truths (:data:`TRUTHS`) are built-in plates with a larger model error than that study (core
shear +30 / -15 %, densities +8 %, a softened region); the measured shapes carry 5 % noise
(fraction of each shape's largest reading).  Layout families (:func:`small_layouts`): a subset
of the default layout, a grid, a cross on the two symmetry axes, a diagonal (where (m,n) and
(n,m) coincide at every sensor: built to alias) and random ones.

Per layout and mode: auto, forced EMS and forced SEREP (method, MAC with the truth, warned),
the shared-basis SEREP of the earlier automatic choice (``naive_mac``: one basis of
n_sensors / 2 modes nearest to any measured frequency), and the pairing of
:func:`hcdamp.expansion.aliasing.identify` against the true pairing (the nominal FE mode most like
the truth shape, full field).  Per basis (the true FE mode plus random others): cond_2, the
largest sensor auto-MAC of the true FE mode with another basis mode and the MAC.
"""

import time

import numpy as np
import xarray as xr

from hcdamp.data import load_sensors
from hcdamp.expansion import diagnostics as dg
from hcdamp.expansion.aliasing import identify, sensor_auto_mac
from hcdamp.expansion.correlate import mac
from hcdamp.expansion.expand import FE_BAND, SEREP_REDUNDANCY, expand
from hcdamp.expansion.femodes import fe_modes
from hcdamp.expansion.measured import measured_modes
from hcdamp.expansion.serep import auto_basis, basis_condition, serep
from hcdamp.validation.studies.expansion_stability import MAC_BROKEN, MAC_GOOD, TARGETS, _measure, perturbed_truth

#: The eight measured modes: the four centre-antinode ones and four more.
TARGETS8 = TARGETS + ("(2,1)", "(1,2)", "(2,2)", "(3,2)")
#: Measurement noise, fraction of each shape's largest reading.
NOISE = 0.05
#: Mesh of the study: no default sensor on a node.
MESH = "57x53"
#: Model errors of the truth (factors on G_xz, G_yz, densities; soft patch: x, y range (m), shear factor).
TRUTHS = {
    "A": dict(gxz=1.30, gyz=0.85, density=1.08, patch=((0.25, 0.35), (0.15, 0.25), 0.6)),
    "B": dict(gxz=0.85, gyz=1.30, density=1.08, patch=((-0.40, -0.20), (-0.30, -0.15), 0.5)),
}
FAMILIES = ("default", "grid", "cross", "diagonal", "random")


def small_layouts(n_sensors, n_random=3, seed=0):
    """Layouts of `n_sensors` (7..13) points (m, plate frame), keyed ``family-n[-k]``.

    ``default`` (the first n of data/sensors.csv), ``grid`` (3 x 3 for 9, 3 x 2 plus one near
    the centre for 7, plus two off-centre points for 11), ``cross`` (the centre and points
    along both symmetry axes), ``diagonal`` (along x / L = y / W) and `n_random` uniform over
    the plate within 80 mm of the edges (seed ``seed + 10 n``).
    """
    n = int(n_sensors)
    d = load_sensors()
    out = {f"default-{n}": np.column_stack([d.x.values, d.y.values])[:n]}
    gx, gy = np.meshgrid([-0.45, 0.0, 0.45], [-0.4, 0.0, 0.4] if n >= 9 else [-0.35, 0.35])
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    extra = np.array([[0.05, 0.02], [0.22, 0.2], [-0.22, -0.2], [0.25, -0.18]])
    out[f"grid-{n}"] = np.vstack([grid, extra[(1 if n >= 9 else 0):]])[:n]
    kx = 2 * int(np.ceil((n - 1) / 4))
    ky = n - 1 - kx
    ax = 0.55 * np.arange(1, kx // 2 + 1) / (kx // 2)
    ay = 0.5 * np.arange(1, ky // 2 + 1) / max(ky // 2, 1)
    pts = [[0.0, 0.0]] + [[s * a, 0.01] for a in ax for s in (1, -1)] + [[0.01, s * a] for a in ay for s in (1, -1)]
    out[f"cross-{n}"] = np.array(pts[:n])
    t = np.linspace(-0.85, 0.85, n)
    out[f"diagonal-{n}"] = np.column_stack([0.7 * t, 0.65 * t])
    rng = np.random.default_rng(seed + 10 * n)
    for k in range(n_random):
        out[f"random-{n}-{k}"] = rng.uniform([-0.62, -0.57], [0.62, 0.57], size=(n, 2))
    return out


def study_layouts(sensor_counts=(7, 9, 11), n_random=3, seed=0):
    """All layouts of :func:`small_layouts` for each sensor count."""
    out = {}
    for n in sensor_counts:
        out.update(small_layouts(n, n_random, seed))
    return out


def _naive_serep(fe, Phi_s, f, phi_m, C):
    """The earlier automatic SEREP: one basis of n_sensors / 2 modes nearest to any measured frequency."""
    idx = auto_basis(fe["frequency"].values, Phi_s, f, dg.MAX_SEREP_CONDITION, max(1, C.shape[0] // SEREP_REDUNDANCY))
    return serep(fe["shape"].values[idx], C, phi_m)[0]


def aliasing_study(layouts=None, truths=("A", "B"), mesh=MESH, noise=NOISE, basis_draws=3, seed=0, progress=None):
    """Auto, EMS and SEREP with 7-11 sensors and eight modes against known truths.

    Parameters
    ----------
    layouts : dict, optional
        Name -> (n, 2) sensor positions (m); :func:`study_layouts` by default.
    truths : sequence of str
        Keys of :data:`TRUTHS`.
    mesh : str
    noise : float
    basis_draws : int
        Random SEREP bases per size and target.
    seed : int
        Noise of layout k under truth t uses seed ``seed + 100 t + k``; bases ``seed + 5000 + 100 t + k``.
    progress : callable, optional

    Returns
    -------
    (xarray.Dataset, xarray.Dataset)
        Over ``case`` (truth x layout x mode): ``truth``, ``layout``, ``family``, ``n_sensors``,
        ``target``, ``{auto,ems,serep}_mac``, ``{auto,ems,serep}_warned``, ``auto_method``,
        ``naive_mac``, ``alias_mac`` (largest sensor auto-MAC of the true FE mode with another
        FE mode in the band), ``alias_near`` (the same over FE modes within the pairing window),
        ``paired_ok`` (identify found the true FE mode), ``ambiguous``, ``serep_paired_mac``,
        ``gap`` and ``noise_gain`` (forced EMS), ``serep_condition`` (forced SEREP's own basis);
        over ``basis``: ``truth``, ``layout``, ``n_sensors``, ``target``, ``n_basis``,
        ``condition``, ``basis_alias`` and ``mac``.  attrs: mesh, noise, cpu_s.
    """
    step = progress or (lambda label: None)
    t0 = time.process_time()
    layouts = study_layouts() if layouts is None else layouts
    rows, bases = [], []
    for ti, tname in enumerate(truths):
        nominal, truth, ft, St = perturbed_truth(mesh, targets=TARGETS8, count=16, **TRUTHS[tname])
        fe = fe_modes(nominal.fe, fmax_hz=FE_BAND * ft.max())
        fe_f, Phi = fe["frequency"].values, fe["shape"].values
        true_fe = np.argmax(mac(St, Phi, nominal.fe.M), axis=1)
        for k, (name, xy) in enumerate(layouts.items()):
            step(f"truth {tname}, layout {name}")
            smap, phi_m = _measure(nominal, xy, St, noise, np.random.default_rng(seed + 100 * ti + k))
            md = measured_modes(ft, phi_m, smap.channels)
            r = {m: expand(nominal.fe, smap, md, method=m, fe=fe) for m in ("ems", "auto", "serep")}
            macs = {m: np.diag(mac(r[m]["shape"].values, St, truth.fe.M)) for m in r}
            Phi_s = np.asarray(smap.C @ Phi.T)
            naive = np.diag(mac(_naive_serep(fe, Phi_s, ft, phi_m, smap.C), St, truth.fe.M))
            ident = identify(fe_f, Phi_s, ft, phi_m, dg.MAX_SENSOR_AUTOMAC)
            auto_mac = sensor_auto_mac(Phi_s)
            m = len(xy)
            for i, t in enumerate(TARGETS8):
                j = true_fe[i]
                near = np.abs(fe_f - ft[i]) <= 0.2 * ft[i]
                near[j] = False
                rows.append(dict(
                    truth=tname, layout=name, family=name.split("-")[0], n_sensors=m, target=t,
                    **{f"{x}_mac": float(macs[x][i]) for x in r},
                    **{f"{x}_warned": bool(r[x]["warning"].values[i]) for x in r},
                    auto_method=str(r["auto"]["method_used"].values[i]), naive_mac=float(naive[i]),
                    alias_mac=float(auto_mac[j].max()), alias_near=float(auto_mac[j][near].max()) if near.any() else 0.0,
                    paired_ok=bool(ident["paired"][i] == j), ambiguous=bool(ident["ambiguous"][i]),
                    serep_paired_mac=float(r["serep"]["paired_mac"].values[i]),
                    gap=float(r["ems"]["gap"].values[i]), noise_gain=float(r["ems"]["noise_gain"].values[i]),
                    serep_condition=float(r["serep"]["serep_condition"].values[i])))
            rng = np.random.default_rng(seed + 5000 + 100 * ti + k)
            others = np.arange(fe_f.size)
            for i, t in enumerate(TARGETS8):
                j = int(true_fe[i])
                for extra in range(1, m // SEREP_REDUNDANCY):
                    for _ in range(basis_draws):
                        idx = [j] + [int(q) for q in rng.choice(np.setdiff1d(others, [j]), extra, replace=False)]
                        shape = serep(Phi[idx], smap.C, phi_m[i:i + 1])[0]
                        bases.append(dict(truth=tname, layout=name, n_sensors=m, target=t, n_basis=len(idx),
                                          condition=basis_condition(Phi_s[:, idx]),
                                          basis_alias=float(auto_mac[j, idx[1:]].max()),
                                          mac=float(mac(shape, St[i], truth.fe.M)[0, 0])))
    attrs = dict(mesh=mesh, noise=noise, n_layouts=len(layouts), truths=",".join(truths),
                 cpu_s=time.process_time() - t0)
    cases = xr.Dataset({k: ("case", np.array([r[k] for r in rows])) for k in rows[0]},
                       coords={"case": np.arange(len(rows))}, attrs=attrs)
    bases_ds = xr.Dataset({k: ("basis", np.array([b[k] for b in bases])) for k in (bases[0] if bases else {})},
                          coords={"basis": np.arange(len(bases))}, attrs=attrs)
    return cases, bases_ds


def rates(cases, method):
    """Misses (MAC < MAC_BROKEN, unwarned) and false alarms (warned, MAC >= MAC_GOOD) of `method`.

    Returns
    -------
    dict
        ``n``, ``broken`` (MAC < MAC_BROKEN), ``missed``, ``good``, ``false_alarms`` (counts) and
        ``min_mac_unwarned``.
    """
    m, w = cases[f"{method}_mac"].values, cases[f"{method}_warned"].values.astype(bool)
    return dict(n=int(m.size), broken=int((m < MAC_BROKEN).sum()), missed=int(((m < MAC_BROKEN) & ~w).sum()),
                good=int((m >= MAC_GOOD).sum()), false_alarms=int(((m >= MAC_GOOD) & w).sum()),
                min_mac_unwarned=float(m[~w].min()) if (~w).any() else np.nan)


def derive_aliasing_thresholds(cases, bases):
    """The separations behind MAX_SENSOR_AUTOMAC and MIN_PAIRED_MAC.

    Returns
    -------
    dict
        ``misid_alias_min``: smallest in-window auto-MAC (``alias_near``) of a mode whose pairing
        by sensor MAC failed; ``paired_ok_alias_max``: largest ``alias_near`` of a correct
        pairing; ``basis_poor_alias_min``: smallest ``basis_alias`` of a well-conditioned basis
        (cond_2 <= MAX_SEREP_CONDITION) with MAC < MAC_GOOD; ``basis_good_alias_max``: largest
        ``basis_alias`` of one with MAC >= MAC_GOOD; ``serep_good_paired_min``: smallest
        ``serep_paired_mac`` of a forced SEREP with MAC >= MAC_GOOD; ``serep_broken_paired_max``:
        largest of one with MAC < MAC_BROKEN; ``auto``, ``ems``, ``serep``: :func:`rates`; and
        the 13-sensor thresholds re-checked (:func:`_combined`).
    """
    near, ok = cases["alias_near"].values, cases["paired_ok"].values.astype(bool)
    cond, ba, bm = bases["condition"].values, bases["basis_alias"].values, bases["mac"].values
    well = cond <= dg.MAX_SEREP_CONDITION
    spm, sm = cases["serep_paired_mac"].values, cases["serep_mac"].values
    fin = np.isfinite(spm)

    def ext(f, v, sel):
        return float(f(v[sel])) if sel.any() else np.nan

    return {
        "misid_alias_min": ext(np.min, near, ~ok),
        "paired_ok_alias_max": ext(np.max, near, ok),
        "n_misidentified": int((~ok).sum()),
        "basis_poor_alias_min": ext(np.min, ba, well & (bm < MAC_GOOD)),
        "basis_good_alias_max": ext(np.max, ba, well & (bm >= MAC_GOOD)),
        "serep_good_paired_min": ext(np.min, spm, fin & (sm >= MAC_GOOD)),
        "serep_broken_paired_max": ext(np.max, spm, fin & (sm < MAC_BROKEN)),
        **({} if "gap" not in cases else _combined(cases, bases)),
        **{k: rates(cases, k) for k in ("auto", "ems", "serep")},
        # the earlier auto: the shared-basis SEREP wherever EMS warned, unwarned while cond_2 was fine
        "naive_wrong": int(((cases["naive_mac"].values < MAC_BROKEN) & cases["ems_warned"].values.astype(bool)).sum()),
        "n_cases": int(cases.sizes["case"]),
        "n_bases": int(bases.sizes["basis"]),
    }


def _combined(cases, bases):
    """The 13-sensor study's separations on this study's data (EMS gap and gain, SEREP cond_2).

    ``gap_broken_max`` / ``gap_poor_max``: largest |gap| of an EMS MAC < MAC_BROKEN / MAC_GOOD;
    ``ems_outside_min_mac``: smallest EMS MAC with |gap| >= MIN_PINNED_GAP and gain <= MAX_NOISE_GAIN;
    ``gain_outside_broken_min``: smallest gain of a broken EMS with |gap| >= MIN_PINNED_GAP (inf: none);
    ``cond_poor_min``: smallest cond_2 of a random basis with MAC < MAC_GOOD; ``cond_good_rate_within``,
    ``cond_good_rate_above``: share of MAC >= MAC_GOOD among random bases with cond_2 <= MAX_SEREP_CONDITION
    and in (MAX_SEREP_CONDITION, 2 MAX_SEREP_CONDITION];
    ``serep_cond_max``: largest cond_2 of the bases forced SEREP chose itself.
    """
    mac_e, gap, gain = cases["ems_mac"].values, np.abs(cases["gap"].values), cases["noise_gain"].values
    outside = gap >= dg.MIN_PINNED_GAP
    cond, bm = bases["condition"].values, bases["mac"].values
    b_low = cond <= dg.MAX_SEREP_CONDITION
    b_mid = (cond > dg.MAX_SEREP_CONDITION) & (cond <= 2 * dg.MAX_SEREP_CONDITION)
    return {
        "gap_broken_max": float(gap[mac_e < MAC_BROKEN].max()),
        "gap_poor_max": float(gap[mac_e < MAC_GOOD].max()),
        "ems_outside_min_mac": float(mac_e[outside & (gain <= dg.MAX_NOISE_GAIN)].min()),
        "gain_outside_broken_min": float(gain[outside & (mac_e < MAC_BROKEN)].min())
        if (outside & (mac_e < MAC_BROKEN)).any() else np.inf,
        "cond_poor_min": float(cond[bm < MAC_GOOD].min()),
        "cond_good_rate_within": float((bm[b_low] >= MAC_GOOD).mean()),
        "cond_good_rate_above": float((bm[b_mid] >= MAC_GOOD).mean()),
        "serep_cond_max": float(np.nanmax(cases["serep_condition"].values)),
    }
