"""Calibrate the L1 particle model on measured damping; predict any scene with intervals.

:func:`calibrate` fits every candidate parameterisation (each declared parameter alone
and each pair, :func:`hcdamp.validation.calibration.parameters.candidates`, or the one
the user names) by the exact grid posterior of
:mod:`hcdamp.validation.calibration.posterior`, cross-validates each by leaving one
configuration (one fill of Table 5) out at a time, and chooses by that cross-validation
error alone - never by the in-sample fit.  :func:`predict` propagates the chosen
posterior to a new scene by evaluating the forward model at representative posterior
points and mixing their predictive distributions (weighted quantiles).
"""

import warnings

import numpy as np

from hcdamp.data.errors import InputError
from hcdamp.validation.calibration import forward, posterior
from hcdamp.validation.calibration.parameters import NEUTRAL, PARAMETERS, candidates, nodes, values

#: Forward-evaluation nodes per parameter (cubic interpolation between them).
N_NODES = 6
#: Nodes added per parameter inside the posterior's support when a candidate is refined
#: (:func:`_refine`; every candidate is).
REFINE_NODES = {1: 6, 2: 3}
#: The support refined: this central share of each parameter's marginal posterior.
REFINE_SUPPORT = (0.001, 0.999)
#: Representative posterior points a prediction evaluates (systematic resampling).  Each costs one
#: L1 solve at 1 Hz lines; 4 keep a calibrated prediction within 2x an uncalibrated one (8 took 2.4x).
N_POINTS = 4
#: A predicted mode frequency within this relative margin of the calibrated range does not warn
#: (the resonances move a few % with fill and parameters between the calibrated configurations).
FREQUENCY_MARGIN = 0.1
#: Candidates whose cross-validation errors differ by less than this (absolute, 0.005 = 0.5
#: points) are tied; the one with fewer parameters wins.
TIE = 0.005
#: A parameter whose 90% interval spans more than this share of its (log) bounds is not
#: constrained by the data (posterior ~ prior).
UNCONSTRAINED_SHARE = 0.8
#: Predictive interval reported (central).
INTERVAL = (0.05, 0.95)


def configuration_scene(test, config):
    """The scene of one measured configuration: the test's scene with its fill, patches, drive."""
    from hcdamp.dem.coupling.scene import read_scene_dict, scene_from_dict
    from hcdamp.validation.overrides import apply_overrides

    d = apply_overrides(read_scene_dict(test.get("scene")), fill=config["fill"],
                        patches=None if config.get("patches") is None else [f"{x},{y}" for x, y in config["patches"]])
    if test.get("amplitude_g") is not None:
        d["excitation"] = dict(d["excitation"], amplitude_g=test["amplitude_g"])
    return scene_from_dict(d)


def _key(params):
    return tuple(round(params[n], 12) for n in PARAMETERS)


_RIGS = []  # the rigs of a running evaluate_all (read by forked workers)


def _task(item):
    ci, params = item
    return forward.evaluate(_RIGS[ci], params)


def evaluate_all(rigs, points, workers=1, progress=None):
    """Forward-evaluate every rig at every parameter point (each distinct point once).

    Returns
    -------
    dict
        ``{(rig index, key): result}`` with ``key`` the rounded parameter values.
    """
    todo, seen = [], set()
    for params in points:
        k = _key(params)
        if k not in seen:
            seen.add(k)
            todo += [(ci, params) for ci in range(len(rigs))]
    _RIGS[:] = rigs
    try:
        if workers > 1:
            import multiprocessing as mp

            with mp.get_context("fork").Pool(workers) as pool:
                results = []
                for r in pool.imap(_task, todo, chunksize=2):
                    results.append(r)
                    if progress:
                        progress(len(results), len(todo))
        else:
            results = []
            for item in todo:
                results.append(_task(item))
                if progress:
                    progress(len(results), len(todo))
    finally:
        _RIGS[:] = []
    return {(ci, _key(p)): r for (ci, p), r in zip(todo, results)}


def _data(configs, rig_labels):
    """Flattened measurements: y (log zeta), their (config, mode position), labels and identification s.d."""
    y, where, names, sd = [], [], [], []
    for ci, c in enumerate(configs):
        for label, z in c["measured"].items():
            if label not in rig_labels[ci]:
                raise InputError(f"mode {label} is not an excited mode of the scene at fill {c['fill']:g} "
                                 f"(excited: {', '.join(rig_labels[ci])})")
            y.append(np.log(z))
            where.append((ci, rig_labels[ci].index(label)))
            names.append(label)
            sd.append(c.get("measured_sd", {}).get(label, 0.0))
    return np.array(y), where, names, np.array(sd)


def _tables(cache, names, node_sets, where, estimator):
    """Node tables of log zeta, identification s.d. and fallbacks: ``(n_1[, n_2], D)``."""
    shape = tuple(len(n) for n in node_sets)
    D = len(where)
    mu, sd, fb = np.full(shape + (D,), np.nan), np.zeros(shape + (D,)), np.zeros(shape + (D,), bool)
    for idx in np.ndindex(*shape):
        p = values(names, [node_sets[a][i] for a, i in enumerate(idx)])
        per_cfg = {}
        for d, (ci, m) in enumerate(where):
            if ci not in per_cfg:
                per_cfg[ci] = forward.observation(cache[(ci, _key(p))], estimator)
            lz, s, f = per_cfg[ci]
            mu[idx + (d,)], sd[idx + (d,)], fb[idx + (d,)] = lz[m], s[m], f[m]
    return mu, sd, fb


def repair_isolated(table, flagged, log_nodes):
    """Replace isolated fallback nodes by the linear interpolation of their two neighbours.

    A node where the chosen estimator gave no number (failed, or a split resonance) holds
    another estimator's value (:func:`hcdamp.validation.calibration.forward.observation`);
    between nodes of the chosen estimator that is a jump the cubic interpolation spreads
    over its neighbours.  Where both neighbours along an axis hold the chosen estimator's
    value, the node gets their interpolation in log theta instead; a run of fallback nodes
    (a region where the estimator fails) keeps the other estimator's values.

    Parameters
    ----------
    table : numpy.ndarray
        ``(n_1[, n_2], D)`` node values.
    flagged : numpy.ndarray of bool
        Same shape: fallback nodes.
    log_nodes : list of numpy.ndarray
        Log of each parameter's nodes.

    Returns
    -------
    numpy.ndarray
        A repaired copy.
    """
    out = np.array(table, float)
    for axis, x in enumerate(log_nodes):
        t, f = np.moveaxis(out, axis, 0), np.moveaxis(flagged, axis, 0)  # views: edits reach `out`
        for i in range(1, x.size - 1):
            iso = f[i] & ~f[i - 1] & ~f[i + 1]
            w = (x[i] - x[i - 1]) / (x[i + 1] - x[i - 1])
            t[i] = np.where(iso, (1 - w) * t[i - 1] + w * t[i + 1], t[i])
    return out


def _marginals(W, axes, names):
    """Per parameter: posterior mean, median, 90% interval, grid marginal, share of bounds."""
    out = []
    wt = W.sum(axis=1).reshape(tuple(a.size for a in axes))
    for a, name in enumerate(names):
        p = PARAMETERS[name]
        marg = wt.sum(axis=tuple(b for b in range(len(axes)) if b != a))
        x = axes[a]
        q = posterior.weighted_quantiles(x, marg, [INTERVAL[0], 0.5, INTERVAL[1]])
        share = float((q[2] - q[0]) / (np.log(p.hi) - np.log(p.lo)))
        dx = x[1] - x[0]
        out.append({
            "name": name, "meaning": p.meaning, "bounds": [p.lo, p.hi],
            "prior": "uniform in log between the bounds",
            "mean": float(np.sum(marg * np.exp(x))), "median": float(np.exp(q[1])),
            "interval_90": [float(np.exp(q[0])), float(np.exp(q[2]))],
            "interval_share_of_bounds": share, "constrained": share <= UNCONSTRAINED_SHARE,
            "marginal": {"values": [float(v) for v in np.exp(x)],
                         "density_per_log_unit": [float(v) for v in marg / dx]},
        })
    return out


def _held_out(mu, sd, y, train, test):
    """Posterior on the `train` values, predictive (5%, median, 95%) of the `test` values: ``(T, 3)`` log."""
    sigma, _ = posterior.sigma_grid()
    Wf = posterior.posterior(mu[:, train], sd[:, train], y[train])
    return posterior.predictive_quantiles(Wf, mu[:, test], sd[:, test], sigma, (INTERVAL[0], 0.5, INTERVAL[1]))


def _fit_candidate(cache, names, y, where, labels, fills, estimator, s_meas, node_sets):
    """Posterior, marginals and leave-one-configuration-out CV of one parameterisation on `node_sets`.

    `s_meas` is each measured value's own identification s.d. (0 for a listed value), added in
    quadrature to the model's.
    """
    mu_n, sd_n, fb = _tables(cache, names, node_sets, where, estimator)
    log_nodes = [np.log(n) for n in node_sets]
    mu_n, sd_n = repair_isolated(mu_n, fb, log_nodes), repair_isolated(sd_n, fb, log_nodes)
    axes = posterior.fine_axes([(np.log(PARAMETERS[n].lo), np.log(PARAMETERS[n].hi)) for n in names])
    mu = posterior.interpolate(log_nodes, mu_n, axes)
    sd = np.hypot(np.maximum(posterior.interpolate(log_nodes, sd_n, axes), 0.0), s_meas[None])
    sigma, _ = posterior.sigma_grid()
    W = posterior.posterior(mu, sd, y)
    q_in = posterior.predictive_quantiles(W, mu, sd, sigma, (0.5,))[:, 0]
    cfg = np.array([c for c, _ in where])
    folds = []
    if len(fills) > 1:
        for ci, fill in enumerate(fills):
            test, train = cfg == ci, cfg != ci
            q = _held_out(mu, sd, y, train, test)
            obs = np.exp(y[test])
            err = np.exp(q[:, 1]) / obs - 1
            inside = (y[test] >= q[:, 0]) & (y[test] <= q[:, 2])
            folds.append({
                "held_out_fill": fill, "modes": [labels[d] for d in np.flatnonzero(test)],
                "measured": obs.tolist(), "predicted_median": np.exp(q[:, 1]).tolist(),
                "interval_90": np.exp(q[:, [0, 2]]).tolist(), "error": err.tolist(),
                "mean_abs_error": float(np.mean(np.abs(err))), "covered": inside.tolist(),
                "coverage_90": float(np.mean(inside)),
            })
    errs = np.concatenate([np.abs(f["error"]) for f in folds]) if folds else np.array([])
    cover = np.concatenate([f["covered"] for f in folds]) if folds else np.array([])
    return {
        "name": "+".join(names), "parameters": list(names),
        "cv": {"folds": folds,
               "mean_abs_error": float(errs.mean()) if errs.size else None,
               "worst_fold_mean_abs_error": max(f["mean_abs_error"] for f in folds) if folds else None,
               "coverage_90": float(cover.mean()) if cover.size else None},
        "in_sample_mean_abs_error": float(np.mean(np.abs(np.exp(q_in - y) - 1))),
        "posterior": _marginals(W, axes, names),
        "fallbacks": int(fb.sum()), "node_values": int(fb.size),
        "nodes": {n: [float(v) for v in ns] for n, ns in zip(names, node_sets)},
        "_state": (W, axes, mu, sd),
    }


def _pick(errors, sizes):
    """Index of the lowest error; within :data:`TIE` of it, the fewest parameters, then the first."""
    best = min(errors)
    return min((i for i, e in enumerate(errors) if e <= best + TIE), key=lambda i: sizes[i])


def refined_nodes(fit, node_sets, k):
    """`node_sets` plus `k` nodes per parameter, uniform in log over the posterior's support.

    The support is :data:`REFINE_SUPPORT` of each marginal; a new node closer than a tenth
    of the new spacing to an existing one is dropped (cubic interpolation between nearly
    coincident nodes amplifies the forward model's own jumps).
    """
    W, axes, _, _ = fit["_state"]
    wt = W.sum(axis=1).reshape(tuple(a.size for a in axes))
    out = []
    for a, ns in enumerate(node_sets):
        marg = wt.sum(axis=tuple(b for b in range(len(axes)) if b != a))
        lo, hi = posterior.weighted_quantiles(axes[a], marg, list(REFINE_SUPPORT))
        new = np.linspace(lo, hi, k)
        old = np.log(ns)
        gap = 0.1 * (hi - lo) / max(k - 1, 1)
        keep = [x for x in new if np.min(np.abs(old - x)) > gap]
        out.append(np.exp(np.sort(np.concatenate([old, keep]))))
    return out


def _refine(fit, cache, rigs, workers, progress, fit_args):
    """Refit `fit` with :func:`refined_nodes` (forward-evaluating the new nodes).

    On Table 5 the free mass fraction's interpolation error inside its 90% interval was 2-11%
    between the coarse nodes 0.46 and 1 and is 0.6% at most after refinement
    (tests/bench/bench_calibrate.py, part 2).
    """
    names = fit["parameters"]
    node_sets = refined_nodes(fit, [np.asarray(fit["nodes"][n]) for n in names], REFINE_NODES[len(names)])
    grid = np.array(np.meshgrid(*node_sets, indexing="ij")).reshape(len(names), -1).T
    todo = [values(names, pt) for pt in grid]
    cache.update(evaluate_all(rigs, [p for p in todo if (0, _key(p)) not in cache], workers, progress))
    return _fit_candidate(cache, names, *fit_args, node_sets)


def selection_cv(fits, y, where, fills):
    """Cross-validation of the whole procedure, the choice of the candidate included (nested).

    For each configuration held out, every candidate is scored by leave-one-configuration-out
    on the others only, the best is chosen as :func:`calibrate` chooses, and that choice,
    fitted on the others, predicts the held-out configuration.  Its error is the honest
    estimate of a calibrated prediction's error: the plain cross-validation of the chosen
    candidate has seen the held-out values when the candidate was chosen.

    Returns
    -------
    dict or None
        ``folds`` (held-out fill, candidate chosen without it, its error and coverage there),
        ``mean_abs_error``, ``worst_fold_mean_abs_error``, ``coverage_90``; None with fewer
        than three configurations (the inner cross-validation needs two).
    """
    cfg = np.array([c for c, _ in where])
    if len(fills) < 3:
        return None
    folds = []
    for ci, fill in enumerate(fills):
        inner = [cj for cj in range(len(fills)) if cj != ci]
        scores = []
        for f in fits:
            _, _, mu, sd = f["_state"]
            errs = []
            for cj in inner:
                train = np.isin(cfg, inner) & (cfg != cj)
                q = _held_out(mu, sd, y, train, cfg == cj)
                errs.append(np.abs(np.exp(q[:, 1] - y[cfg == cj]) - 1))
            scores.append(float(np.concatenate(errs).mean()))
        pick = fits[_pick(scores, [len(f["parameters"]) for f in fits])]
        outer = pick["cv"]["folds"][ci]
        folds.append({"held_out_fill": fill, "chosen": pick["name"], "inner_cv_mean_abs_error": min(scores),
                      "error": outer["error"], "mean_abs_error": outer["mean_abs_error"],
                      "covered": outer["covered"], "coverage_90": outer["coverage_90"]})
    errs = np.concatenate([np.abs(f["error"]) for f in folds])
    cover = np.concatenate([f["covered"] for f in folds])
    return {"folds": folds, "mean_abs_error": float(errs.mean()),
            "worst_fold_mean_abs_error": max(f["mean_abs_error"] for f in folds),
            "coverage_90": float(cover.mean())}


def _choose(fits):
    """Lowest cross-validation mean |error|; within :data:`TIE`, fewer parameters, then order."""
    scored = [f for f in fits if f["cv"]["mean_abs_error"] is not None]
    if not scored:
        only = fits[0]
        return only, "the only candidate (one configuration: no cross-validation possible)"
    best = min(f["cv"]["mean_abs_error"] for f in scored)
    pick = scored[_pick([f["cv"]["mean_abs_error"] for f in scored], [len(f["parameters"]) for f in scored])]
    why = (f"lowest leave-one-configuration-out mean |error| ({pick['cv']['mean_abs_error']:.1%}"
           + (f"; within {TIE:.1%} of the best {best:.1%}, fewest parameters" if pick["cv"]["mean_abs_error"] > best else "")
           + f") of {len(scored)} candidates; chosen by cross-validation, not by the in-sample fit")
    return pick, why


def calibrate(test, parameters=None, estimator=forward.ESTIMATORS[0], n_nodes=N_NODES, workers=1, progress=None,
              pairs=False):
    """Calibrate the L1 particle model on measured damping.

    Parameters
    ----------
    test : dict
        :func:`hcdamp.validation.calibration.calfile.read_test` output.
    parameters : tuple of str, optional
        Fit only this parameterisation (1 or 2 names); default every candidate
        (:func:`hcdamp.validation.calibration.parameters.candidates`).
    estimator : str
        Of :data:`hcdamp.validation.calibration.forward.ESTIMATORS`.
    n_nodes : int
        Forward-evaluation nodes per parameter (>= 4).
    workers : int
        Processes for the forward evaluations.
    progress : callable, optional
        ``progress(done, total)`` after each evaluation.
    pairs : bool
        Score every pair of candidate parameters too (each pair costs about as much as all
        the single parameters together).

    Returns
    -------
    dict
        The CAL.json content (see docs/formats.md).

    Raises
    ------
    InputError
        Fewer measured values than parameters; an unknown estimator or mode.

    Warns
    -----
    RuntimeWarning
        When a chosen parameter is not constrained by the data (its 90% interval covers
        more than :data:`UNCONSTRAINED_SHARE` of its bounds).
    """
    import time

    import hcdamp

    t0 = time.perf_counter()
    if estimator not in forward.ESTIMATORS:
        raise InputError(f"unknown estimator {estimator!r}; the calibration offers {', '.join(forward.ESTIMATORS)}")
    if n_nodes < 4:
        raise InputError("the cubic interpolation needs at least 4 nodes per parameter")
    cands = [tuple(parameters)] if parameters else candidates(pairs)
    neutral = _key(values((), ()))
    scenes = [configuration_scene(test, c) for c in test["configurations"]]
    rigs = [forward.make_rig(s) for s in scenes]
    probe = evaluate_all(rigs, [values((), ())], 1)
    if any(c.get("frf") for c in test["configurations"]):  # measured FRFs: identified like the model
        from hcdamp.validation.calibration.measured import identify_rows

        test = identify_rows(test, [probe[(ci, neutral)]["labels"] for ci in range(len(rigs))],
                             [probe[(ci, neutral)]["frequency_hz"] for ci in range(len(rigs))], estimator)
        keep = [ci for ci, c in enumerate(test["configurations"]) if c["measured"]]
        test["skipped"] += [f"fill {c['fill']:g} ({c['frf']}): no mode identified"
                            for c in test["configurations"] if not c["measured"]]
        test = dict(test, configurations=[test["configurations"][ci] for ci in keep])
        scenes, rigs = [scenes[ci] for ci in keep], [rigs[ci] for ci in keep]
        probe = {(new, neutral): probe[(old, neutral)] for new, old in enumerate(keep)}
        if not keep:
            raise InputError(f"{test['source']}: no mode could be identified in any FRF file "
                             f"({'; '.join(test['skipped'])})")
    configs = test["configurations"]
    n_data = sum(len(c["measured"]) for c in configs)
    k = max(len(c) for c in cands)
    if n_data < k:
        raise InputError(f"{test['source']}: {n_data} measured value(s) cannot calibrate {k} parameters")
    if len(configs) < 2 and len(cands) > 1:
        raise InputError(f"{test['source']}: one configuration allows no cross-validation to choose a "
                         f"parameterisation; name one with --parameters")
    rig_labels = [probe[(ci, neutral)]["labels"] for ci in range(len(rigs))]
    y, where, labels, s_meas = _data(configs, rig_labels)
    points = [values(names, pt) for names in cands
              for pt in np.array(np.meshgrid(*[nodes(n, n_nodes) for n in names], indexing="ij")).reshape(len(names), -1).T]
    cache = evaluate_all(rigs, [p for p in points if _key(p) != neutral], workers, progress)
    cache.update(probe)  # the neutral point is a node of every candidate: evaluated once, by the probe
    fills = [c["fill"] for c in configs]
    fit_args = (y, where, labels, fills, estimator, s_meas)
    fits = [_fit_candidate(cache, names, *fit_args, [nodes(n, n_nodes) for n in names]) for names in cands]
    fits = [_refine(f, cache, rigs, workers, progress, fit_args) for f in fits]
    chosen, why = _choose(fits)
    nested = selection_cv(fits, y, where, fills) if len(fits) > 1 else None
    W, axes, mu, sd = chosen["_state"]
    sigma, _ = posterior.sigma_grid()
    idx, share = posterior.systematic_resample(W, N_POINTS)
    grid = np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(axes), -1).T
    pts = [{"values": {n: float(np.exp(grid[g, a])) for a, n in enumerate(chosen["parameters"])},
            "weight": float(w), "sigma_weights": (W[g] / W[g].sum()).tolist()} for g, w in zip(idx, share)]
    # the calibrated frequencies: the model's resonances at the node nearest the posterior median
    near = [np.asarray(chosen["nodes"][n])[np.argmin(np.abs(np.log(np.asarray(chosen["nodes"][n]) / p["median"])))]
            for n, p in zip(chosen["parameters"], chosen["posterior"])]
    freqs = np.concatenate([cache[(ci, _key(values(chosen["parameters"], near)))]["frequency_hz"]
                            for ci in range(len(rigs))])
    for p in chosen["posterior"]:
        if not p["constrained"]:
            warnings.warn(f"{p['name']} is not constrained by the data: its 90% interval covers "
                          f"{p['interval_share_of_bounds']:.0%} of its bounds (posterior ~ prior)",
                          RuntimeWarning, stacklevel=2)
    table = [{key: v for key, v in f.items() if key != "_state"} for f in fits]
    return {
        "schema": "hcdamp-calibration", "schema_version": 1,
        "software": {"name": "hcdamp", "version": hcdamp.__version__},
        "chosen": {"name": chosen["name"], "parameters": chosen["parameters"], "reason": why},
        "parameters": chosen["posterior"],
        "candidates": table,
        "selection_cv": nested,
        "calibrated_on": {
            "source": test["source"], "skipped": test["skipped"],
            "configurations": [{"fill": c["fill"], "patch_centres_m": c.get("patches") or
                                [list(p.centre) for p in s.patches], "amplitude_g": s.excitation.amplitude_g,
                                "measured": c["measured"], "measured_from": c.get("frf"),
                                "measured_sd": c.get("measured_sd")} for c, s in zip(configs, scenes)],
            "fills": sorted(set(fills)), "amplitudes_g": sorted({s.excitation.amplitude_g for s in scenes}),
            "frequency_hz": [float(np.nanmin(freqs)), float(np.nanmax(freqs))],
            "modes": sorted(set(labels)), "n_values": int(n_data),
        },
        "likelihood": {
            "data": "natural log of the damping ratio",
            "sigma_prior": f"log-uniform on [{posterior.SIGMA_LO}, {posterior.SIGMA_HI}] (the source gives no "
                           f"uncertainty: marginalised)",
            "identification": f"half the range of the log damping by the estimators {', '.join(forward.ESTIMATORS)}, "
                              f"added in quadrature; {forward.FALLBACK_IDENT_SD:.3f} where the chosen estimator "
                              f"failed (the next one that gave a number stands in); a value identified from "
                              f"measured FRFs adds its own (half the log range of the protocol's half-power, "
                              f"circle and LSCF values) in quadrature",
            "posterior": f"exact grid quadrature ({posterior.FINE_1D} or {posterior.FINE_2D}^2 points in log theta, "
                         f"{posterior.N_SIGMA} in sigma); forward model at {n_nodes} nodes per parameter (uniform in log) plus "
                         f"{REFINE_NODES[1]} (one parameter) or {REFINE_NODES[2]} (a pair) inside the "
                         f"posterior's support, cubic "
                         f"interpolation in log theta",
        },
        "forward_model": {
            "fidelity": "L1", "estimator": estimator, "resolution_hz": forward.FORWARD_RESOLUTION_HZ,
            "description": "harmonic balance of the modal plate with the shipped describing-function maps "
                           "(parameters applied as map factors and a drive factor), read like a test",
        },
        "prediction": {"sigma": sigma.tolist(), "points": pts, "interval": list(INTERVAL),
                       "method": f"{N_POINTS} systematic-resampling points of the posterior; each a normal "
                                 f"mixture over its conditional sigma; weighted quantiles"},
        "cost_s": time.perf_counter() - t0, "evaluations": len(cache),
    }


def predict(cal, scene):
    """Calibrated damping of a scene's excited modes: posterior-predictive median and 90% interval.

    Parameters
    ----------
    cal : dict
        A validated calibration (:func:`hcdamp.validation.calibration.calfile.read_calibration`).
    scene : dem.coupling.scene.Scene

    Returns
    -------
    dict
        ``{label: {"damping_ratio", "damping_ratio_interval", "frequency_hz",
        "damping_ratio_a_priori"}}`` (None with a ``reason`` where the model gives no number;
        ``estimator_fallback`` where the calibration's estimator failed at some posterior
        points and another stood in);
        the a-priori value is the forward model at the neutral parameters, by the calibration's
        own estimator, so that a-priori and calibrated compare like with like.

    Warns
    -----
    RuntimeWarning
        A fill, drive amplitude or mode frequency outside the calibrated range; a mode
        the calibration did not see; a mode read by a stand-in estimator.
    """
    est = cal["forward_model"]["estimator"]
    rig = forward.make_rig(scene, cal["forward_model"]["resolution_hz"])
    pts = cal["prediction"]["points"]
    sigma = np.asarray(cal["prediction"]["sigma"], float)
    rows = [forward.evaluate(rig, values(list(p["values"]), list(p["values"].values()))) for p in pts]
    labels = rows[0]["labels"]
    obs = [forward.observation(r, est) for r in rows]
    mu = np.array([o[0] for o in obs])  # (K, M)
    sd = np.array([o[1] for o in obs])
    stood_in = np.array([o[2] for o in obs]).sum(axis=0)  # (M,) posterior points where est gave no number
    W = np.array([p["weight"] * np.asarray(p["sigma_weights"], float) for p in pts])
    q = posterior.predictive_quantiles(W, mu, sd, sigma, (cal["prediction"]["interval"][0], 0.5,
                                                          cal["prediction"]["interval"][1]))
    freq = np.median(np.array([r["frequency_hz"] for r in rows]), axis=0)
    prior = forward.observation(forward.evaluate(rig, dict(NEUTRAL)), est)[0]  # log damping, (M,)
    on = cal["calibrated_on"]
    _range_warnings(scene, on, labels, freq)
    out = {}
    for m, label in enumerate(labels):
        a_priori = float(np.exp(prior[m])) if np.isfinite(prior[m]) else None
        if np.isfinite(q[m, 1]):
            out[label] = {"damping_ratio": float(np.exp(q[m, 1])),
                          "damping_ratio_interval": [float(np.exp(q[m, 0])), float(np.exp(q[m, 2]))],
                          "frequency_hz": float(freq[m]), "damping_ratio_a_priori": a_priori}
            if stood_in[m]:
                why = (f"{label}: the {est} estimator gave no number at {int(stood_in[m])} of {len(pts)} posterior "
                       f"points; the next of {', '.join(forward.ESTIMATORS)} that did stood in there, with "
                       f"identification s.d. {forward.FALLBACK_IDENT_SD:.3f}")
                out[label]["estimator_fallback"] = why
                warnings.warn(why, RuntimeWarning, stacklevel=2)
        else:
            out[label] = {"damping_ratio": None, "damping_ratio_interval": None, "frequency_hz": float(freq[m]),
                          "damping_ratio_a_priori": a_priori,
                          "reason": "no estimator gave a damping ratio at any posterior point"}
    return out


def _range_warnings(scene, on, labels, freq):
    tol = 1e-6
    fills = [p.fill for p in scene.patches if p.particles_per_cell > 0]
    lo, hi = min(on["fills"]), max(on["fills"])
    out = [f for f in fills if not lo - tol <= f <= hi + tol]
    if out:
        warnings.warn(f"fill {', '.join(f'{f:g}' for f in out)} lies outside the calibrated fills "
                      f"{lo:g}-{hi:g}: the calibrated damping is extrapolated", RuntimeWarning, stacklevel=3)
    a, alo, ahi = scene.excitation.amplitude_g, min(on["amplitudes_g"]), max(on["amplitudes_g"])
    if not alo * (1 - tol) <= a <= ahi * (1 + tol):
        warnings.warn(f"drive {a:g} g lies outside the calibrated amplitudes {alo:g}-{ahi:g} g: "
                      f"the calibrated damping is extrapolated", RuntimeWarning, stacklevel=3)
    flo, fhi = on["frequency_hz"]
    for label, f in zip(labels, freq):
        if label not in on["modes"]:
            warnings.warn(f"mode {label} was not among the calibrated modes ({', '.join(on['modes'])})",
                          RuntimeWarning, stacklevel=3)
        elif np.isfinite(f) and not flo * (1 - FREQUENCY_MARGIN) <= f <= fhi * (1 + FREQUENCY_MARGIN):
            warnings.warn(f"mode {label} at {f:.0f} Hz lies outside the calibrated frequencies "
                          f"{flo:.0f}-{fhi:.0f} Hz (+-{FREQUENCY_MARGIN:.0%})", RuntimeWarning, stacklevel=3)


def apply_to_modes(modes, scene, cal, source):
    """Replace each mode's ``damping_ratio`` by the calibrated one (``hcdamp simulate --calibration``).

    Parameters
    ----------
    modes : list of dict
        :func:`hcdamp.validation.simulate.run_fidelity` modes (L1), changed in place:
        ``damping_ratio_a_priori`` is the uncalibrated model by the calibration's estimator
        (the like-for-like values stay in ``damping_by_estimator``); ``damping_ratio`` becomes the
        posterior-predictive median and ``damping_ratio_interval`` its 90% interval
        (None, with ``calibration_reason``, where the calibrated model gives no number;
        ``calibration_estimator_fallback`` where another estimator stood in for the
        calibration's at some posterior points);
        ``frequency_hz_calibrated`` is the calibrated model's resonance (median over the
        representative points; ``frequency_hz`` stays the a-priori one).
    scene : dem.coupling.scene.Scene
    cal : dict
        Validated calibration.
    source : str
        The calibration file, named in the result.

    Returns
    -------
    dict
        What was applied: file, parameters with their posterior medians and intervals,
        what they were calibrated on, the estimator.
    """
    pred = predict(cal, scene)
    for m in modes:
        p = pred.get(m.get("label"))
        m["damping_ratio_a_priori"] = None if p is None else p["damping_ratio_a_priori"]
        if p is None:
            m["damping_ratio"], m["damping_ratio_interval"] = None, None
            m["calibration_reason"] = "the calibrated forward model does not report this mode"
            continue
        m["damping_ratio"], m["damping_ratio_interval"] = p["damping_ratio"], p["damping_ratio_interval"]
        m["frequency_hz_calibrated"] = p["frequency_hz"]
        if "reason" in p:
            m["calibration_reason"] = p["reason"]
        if "estimator_fallback" in p:
            m["calibration_estimator_fallback"] = p["estimator_fallback"]
    on = cal["calibrated_on"]
    return {"file": str(source), "chosen": cal["chosen"]["name"],
            "parameters": [{k: p[k] for k in ("name", "median", "interval_90")} for p in cal["parameters"]],
            "estimator": cal["forward_model"]["estimator"],
            "calibrated_on": {k: on[k] for k in ("source", "fills", "amplitudes_g", "frequency_hz", "modes")},
            "interval": cal["prediction"]["interval"]}
