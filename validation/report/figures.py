"""Figures of the correlation report, each a pure function of xarray inputs.

Every function returns a :class:`matplotlib.figure.Figure` (object-oriented API, no
pyplot state, so figures can be built in any thread and closed by garbage
collection).  Axes carry units, every plotted series a legend entry.  Inputs follow
docs/formats.md:

* frf: ``frf(frequency, response, reference)`` complex, ``coherence(...)``;
* modes: ``frequency(mode)`` (Hz), ``damping_ratio(mode)``, ``shape(mode, dof)``;
* stabilization (:func:`hcdamp.ema.stabilization.diagram`): over ``pole``, ``order``,
  ``frequency`` (Hz) and booleans ``stable_frequency``, ``stable_damping``, ``stable``;
* expanded shapes: ``shape(mode, dof)`` with dof coords ``x``, ``y`` (m) and
  ``component`` (only ``UZ`` is drawn).
"""

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullFormatter
from matplotlib.tri import Triangulation

#: Channels the paper plots (its Figures 9-11).
PAPER_CHANNELS = ("1Z", "2Z", "5Z", "10Z")

_METHOD_STYLE = {
    "lscf": dict(color="C0", marker="o"),
    "half-power": dict(color="C1", marker="s"),
    "circle": dict(color="C2", marker="^"),
}


def _style(method, i):
    return _METHOD_STYLE.get(method, dict(color=f"C{3 + i}", marker="D"))


def _pick_reference(frf, reference=None):
    """Return the FRF and coherence for one reference channel, as (frequency, response)."""
    if "reference" not in frf.dims:
        return frf
    ref = reference if reference is not None else frf["reference"].values[0]
    return frf.sel(reference=ref)


def _phase_deg(h):
    """Phase in degrees with NaN at the ±180° wraps, so lines do not jump across the axis."""
    ph = np.degrees(np.angle(h))
    jump = np.flatnonzero(np.abs(np.diff(ph)) > 180)
    return np.insert(ph, jump + 1, np.nan), jump + 1


def _phase_plot(ax, f, h, **kw):
    ph, at = _phase_deg(h)
    ax.plot(np.insert(np.asarray(f, dtype=float), at, np.nan), ph, **kw)


def frf_overlay(test, model=None, channel="1Z", reference=None):
    """Test versus model FRF at one response channel: |H| (log), phase and coherence.

    Parameters
    ----------
    test : xarray.Dataset
        frf schema; ``coherence`` is drawn when present.
    model : xarray.Dataset, optional
        frf schema, evaluated at the same channels (frequency grids may differ).
    channel : str
        Response channel name.
    reference : str, optional
        Reference channel (the first one by default).

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = _pick_reference(test, reference)
    units = test.attrs.get("units", "")
    fig = Figure(figsize=(8.0, 6.2), layout="constrained")
    ax_mag, ax_ph, ax_coh = fig.subplots(3, 1, sharex=True, height_ratios=[3, 1.6, 1.2])
    f = t["frequency"].values
    h = t["frf"].sel(response=channel).values
    ax_mag.semilogy(f, np.abs(h), color="k", lw=1.0, label=f"test {channel}")
    _phase_plot(ax_ph, f, h, color="k", lw=0.8, label="test")
    if model is not None and channel in model["response"].values:
        m = _pick_reference(model, reference)
        hm = m["frf"].sel(response=channel).values
        fm = m["frequency"].values
        label = model.attrs.get("label", "model")
        ax_mag.semilogy(fm, np.abs(hm), color="C3", lw=1.2, ls="--", label=f"{label} {channel}")
        _phase_plot(ax_ph, fm, hm, color="C3", lw=0.9, ls="--", label=label)
    if "coherence" in t:
        ax_coh.plot(f, t["coherence"].sel(response=channel).values, color="C0", lw=0.8, label="coherence")
        ax_coh.legend(loc="lower right")
    else:
        ax_coh.text(0.5, 0.5, "no coherence in the test data", transform=ax_coh.transAxes, ha="center", va="center")
    ax_mag.set_ylabel(f"|H| ({units})" if units else "|H|")
    ax_mag.set_title(f"FRF at {channel} (reference {t['reference'].item() if 'reference' in t.coords else '-'})")
    ax_mag.legend(loc="upper right")
    ax_mag.grid(True, which="both", alpha=0.3)
    ax_ph.set_ylabel("phase (deg)")
    ax_ph.set_ylim(-190, 190)
    ax_ph.set_yticks([-180, -90, 0, 90, 180])
    ax_ph.grid(True, alpha=0.3)
    ax_coh.set_ylabel("coherence")
    ax_coh.set_ylim(0, 1.05)
    ax_coh.set_xlabel("frequency (Hz)")
    ax_coh.grid(True, alpha=0.3)
    return fig


def pole_status(stab):
    """Return per pole "stable" (f, ζ, MAC), "fd" (f and ζ), "f" (f only) or "new"."""
    sf = np.asarray(stab["stable_frequency"].values, dtype=bool)
    sd = np.asarray(stab["stable_damping"].values, dtype=bool)
    st = np.asarray(stab["stable"].values, dtype=bool)
    return np.where(st, "stable", np.where(sf & sd, "fd", np.where(sf, "f", "new")))


def stabilization_diagram(stab, frf=None, selected=None):
    """Stabilization diagram: model order versus pole frequency, marked by status.

    Parameters
    ----------
    stab : xarray.Dataset
        Over ``pole``: ``order`` (int), ``frequency`` (Hz), booleans
        ``stable_frequency``, ``stable_damping`` and ``stable`` (f, ζ and MAC).
    frf : xarray.Dataset, optional
        Drawn behind as the sum over channels of |H| (a mode indicator), right axis.
    selected : xarray.Dataset, optional
        The modes selected automatically (``frequency(mode)``), drawn as vertical lines.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(8.0, 4.8), layout="constrained")
    ax = fig.subplots()
    status = pole_status(stab)
    styles = {
        "stable": dict(marker="o", color="C2", label="stable (f, ζ, MAC)"),
        "fd": dict(marker="x", color="C0", label="stable in f and ζ"),
        "f": dict(marker=".", color="C1", label="stable in f"),
        "new": dict(marker="+", color="0.6", label="new / unstable"),
    }
    for key in np.unique(status):
        st = styles.get(key, dict(marker="+", color="0.6", label=key))
        sel = status == key
        ax.scatter(stab["frequency"].values[sel], stab["order"].values[sel], s=16, lw=0.8,
                   marker=st["marker"], color=st["color"], label=st["label"])
    if selected is not None:
        for i, fs in enumerate(np.atleast_1d(selected["frequency"].values)):
            ax.axvline(fs, color="C2", lw=0.6, alpha=0.6, label="selected" if i == 0 else None)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("model order")
    ax.set_title("Stabilization diagram (LSCF)")
    if frf is not None:
        ax2 = ax.twinx()
        mif = np.abs(frf["frf"]).sum(dim=[d for d in frf["frf"].dims if d != "frequency"])
        ax2.semilogy(frf["frequency"].values, mif.values, color="k", lw=0.6, alpha=0.5, label="Σ|H|")
        ax2.set_ylabel(f"Σ|H| ({frf.attrs.get('units', '')})")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, loc="upper left", fontsize=8)
    else:
        ax.legend(loc="upper left", fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig


def mac_heatmap(mac, test_frequency=None, model_frequency=None, model_labels=None):
    """MAC matrix (test modes by model modes) as an annotated heat map.

    Parameters
    ----------
    mac : xarray.DataArray
        Two dims, test modes first, values in [0, 1].
    test_frequency, model_frequency : array_like, optional
        Frequencies (Hz) for the tick labels.
    model_labels : sequence of str, optional
        Shape labels such as ``"(1,1)"`` for the model modes.

    Returns
    -------
    matplotlib.figure.Figure
    """
    values = np.asarray(mac.values, dtype=float)
    n_t, n_m = values.shape
    fig = Figure(figsize=(1.6 + 0.62 * n_m, 1.4 + 0.5 * n_t), layout="constrained")
    ax = fig.subplots()
    im = ax.imshow(values, vmin=0.0, vmax=1.0, cmap="viridis", aspect="auto")
    for i in range(n_t):
        for j in range(n_m):
            ax.text(j, i, f"{values[i, j]:.2f}", ha="center", va="center", fontsize=7,
                    color="k" if values[i, j] > 0.6 else "w")
    tt = [f"{k + 1}" + (f"\n{test_frequency[k]:.1f} Hz" if test_frequency is not None else "") for k in range(n_t)]
    mt = []
    for k in range(n_m):
        s = f"{model_labels[k]}" if model_labels is not None else f"{k + 1}"
        if model_frequency is not None:
            s += f"\n{model_frequency[k]:.0f} Hz"
        mt.append(s)
    ax.set_yticks(range(n_t), tt, fontsize=7)
    ax.set_xticks(range(n_m), mt, fontsize=7, rotation=0)
    ax.set_ylabel("test mode")
    ax.set_xlabel("model mode")
    ax.set_title("MAC (test vs model)")
    fig.colorbar(im, ax=ax, label="MAC")
    return fig


def mode_shape_contours(expanded, sensors=None, max_modes=6, plate_size=None):
    """Expanded mode shapes as filled contours of the out-of-plane component on the plate.

    Parameters
    ----------
    expanded : xarray.Dataset
        ``shape(mode, dof)`` with dof coords ``x``, ``y`` (m) and ``component``;
        ``frequency(mode)`` (Hz) and optional ``method_used(mode)`` in the titles.
    sensors : xarray.Dataset, optional
        Sensor layout (coords ``x``, ``y`` over ``channel``), drawn as labelled dots.
    max_modes : int
        At most this many modes are drawn.
    plate_size : tuple of float, optional
        (L, W) in m, to draw the clamped edges.

    Returns
    -------
    matplotlib.figure.Figure
    """
    shape = expanded["shape"]
    if "component" in shape.coords:
        shape = shape.where(shape["component"] == "UZ", drop=True)
    x = shape["x"].values
    y = shape["y"].values
    tri = Triangulation(x, y)
    n = min(shape.sizes["mode"], max_modes)
    ncol = min(n, 3)
    nrow = int(np.ceil(n / ncol))
    fig = Figure(figsize=(3.3 * ncol + 0.6, 3.0 * nrow), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
    for k in range(n):
        ax = axes[k]
        phi = np.asarray(shape.isel(mode=k).values)
        if np.iscomplexobj(phi):
            # Rotate to the phase of the largest entry so the real part carries the shape.
            phi = np.real(phi * np.exp(-1j * np.angle(phi[np.argmax(np.abs(phi))])))
        peak = np.max(np.abs(phi))
        phi = phi / peak if peak > 0 else phi
        cs = ax.tricontourf(tri, phi, levels=np.linspace(-1, 1, 17), cmap="RdBu_r")
        ax.tricontour(tri, phi, levels=[0.0], colors="k", linewidths=0.6)
        if sensors is not None:
            ax.plot(sensors["x"].values, sensors["y"].values, "k.", ms=4)
        if plate_size is not None:
            L, W = plate_size
            ax.plot([-L / 2, L / 2, L / 2, -L / 2, -L / 2], [-W / 2, -W / 2, W / 2, W / 2, -W / 2], "k-", lw=1.2)
        title = f"mode {k + 1}"
        if "frequency" in expanded:
            title += f": {float(expanded['frequency'].isel(mode=k)):.1f} Hz"
        if "method_used" in expanded:
            title += f" ({expanded['method_used'].isel(mode=k).item()})"
        ax.set_title(title, fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.colorbar(cs, ax=axes[:n].tolist(), label="normalised w (1)", shrink=0.8)
    return fig


def damping_vs_fill(table5, ours=()):
    """Damping ratio versus fill fraction, per mode: the paper's Table 5 and this run.

    Parameters
    ----------
    table5 : xarray.Dataset
        :func:`hcdamp.data.load_damping_table` (``exp``, ``comp`` over fill_fraction, mode).
    ours : xarray.DataArray or sequence of them
        ``damping_ratio(fill_fraction, mode)`` series, same ``mode`` numbering (NaN where
        a mode was not identified); attrs ``label`` names each.  A single fill fraction
        is drawn as stars, several as a line.

    Returns
    -------
    matplotlib.figure.Figure
    """
    series = [ours] if isinstance(ours, xr.DataArray) else list(ours)
    modes = table5["mode"].values
    fig = Figure(figsize=(8.0, 5.6), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    ff = table5["fill_fraction"].values * 100
    for ax, m in zip(axes, modes):
        lab = table5["label"].sel(mode=m).item()
        ax.plot(ff, table5["exp"].sel(mode=m).values * 100, "ko", label="paper, test")
        ax.plot(ff, table5["comp"].sel(mode=m).values * 100, "s--", color="0.5", mfc="none", label="paper, DEM-FE")
        for i, o in enumerate(series):
            o = o.sel(mode=m)
            style = dict(marker="*", ls="none", ms=11) if o.sizes["fill_fraction"] == 1 else dict(marker="^", ls="-")
            ax.plot(o["fill_fraction"].values * 100, o.values * 100, color=f"C{3 + i}",
                    label=o.attrs.get("label", "this run"), **style)
        ax.set_title(f"mode {m} {lab}", fontsize=9)
        ax.set_ylabel("ζ (%)")
        ax.grid(True, alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel("fill fraction (%)")
    axes[0].legend(fontsize=7)
    return fig


def speed_accuracy(timings):
    """CPU time versus error of the run's methods (log-log), Pareto front marked.

    Parameters
    ----------
    timings : xarray.Dataset
        Over ``method``: ``cpu_s`` (s) and ``damping_error`` (relative, 1; NaN
        where no reference exists - those are drawn on the lower axis line).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(6.4, 4.4), layout="constrained")
    ax = fig.subplots()
    cpu = np.maximum(np.asarray(timings["cpu_s"].values, dtype=float), 1e-4)
    err = np.abs(np.asarray(timings["damping_error"].values, dtype=float)) * 100
    names = [str(m) for m in timings["method"].values]
    known = np.isfinite(err)
    # Methods without a reference sit on a band below the lowest error, labelled as such.
    band = np.nanmin(err[known]) / 4 if known.any() and np.nanmin(err[known]) > 0 else 1e-2
    for i, name in enumerate(names):
        st = _style(name, i)
        y = err[i] if known[i] else band
        ax.scatter(cpu[i], y, s=60, marker=st["marker"], color=st["color"],
                   facecolors=st["color"] if known[i] else "none",
                   label=name if known[i] else f"{name} (no reference)")
        ax.annotate(name, (cpu[i], y), textcoords="offset points", xytext=(6, 4), fontsize=8)
    if not known.all():
        ax.axhline(band, color="0.7", lw=0.8, ls="--")
        ax.annotate("no reference", (0.01, band), xycoords=("axes fraction", "data"), fontsize=7,
                    color="0.4", va="bottom")
    front = pareto_front(cpu, err)
    if front.size > 1:
        order = front[np.argsort(cpu[front])]
        ax.step(cpu[order], err[order], "k:", where="post", lw=1, label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.margins(0.25)
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("CPU time (s)")
    ax.set_ylabel("mean |damping error| (%)")
    ax.set_title("Speed vs accuracy of this run's methods")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def mark_pareto(ax, cost, error, on):
    """Mark the Pareto front on log-log axes: a dotted staircase through the points `on` and rings.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    cost, error : numpy.ndarray
        Plotted coordinates of every point (e.g. CPU s and error %).
    on : numpy.ndarray of bool
        Which points are on the front (:func:`pareto_front`).
    """
    idx = np.flatnonzero(on)
    order = idx[np.argsort(cost[idx])]
    ax.step(cost[order], error[order], "k:", where="post")
    ax.scatter(cost[order], error[order], s=150, facecolors="none", edgecolors="k", label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")


def pareto_front(cost, error):
    """Return the indices of the points not dominated in (cost, error), both minimised.

    NaN errors are never on the front.
    """
    cost = np.asarray(cost, dtype=float)
    error = np.asarray(error, dtype=float)
    ok = np.flatnonzero(np.isfinite(cost) & np.isfinite(error))
    front = [
        i for i in ok
        if not np.any((cost[ok] <= cost[i]) & (error[ok] <= error[i]) & ((cost[ok] < cost[i]) | (error[ok] < error[i])))
    ]
    return np.asarray(front, dtype=int)
