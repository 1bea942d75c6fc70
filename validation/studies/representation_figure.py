"""JSON document and figure of the L1 representation study (:mod:`hcdamp.validation.studies.representation`)."""

import numpy as np
from matplotlib.figure import Figure


def _num(v):
    v = float(v)
    return v if np.isfinite(v) else None


def representation_doc(sweep, match, error):
    """One JSON-ready dict of an acting-cells sweep, its matching counts and its Table 5 error.

    Parameters
    ----------
    sweep : xarray.Dataset
        :func:`~hcdamp.validation.studies.representation.acting_cells_sweep` output.
    match : xarray.Dataset
        :func:`~hcdamp.validation.studies.representation.match_acting_cells` of it.
    error : xarray.Dataset
        :func:`~hcdamp.validation.studies.representation.paper_error` of it over (fill, mode).

    Returns
    -------
    dict
        ``cases`` (fill, acting_cells, mode, label, damping_ratio, exp), ``errors`` (per
        acting count: mean/max |relative error| vs the experiment), ``match`` (per fill and
        mode: acting cells, fraction, status) and the sweep's attrs.
    """
    z = sweep["damping_ratio"].transpose("fill", "acting_cells", "mode").values
    labels = [str(v) for v in sweep["label"].values]
    cases = [{"fill": float(f), "acting_cells": float(n), "mode": int(m), "label": labels[k],
              "damping_ratio": _num(z[a, b, k]), "exp": _num(sweep["exp"].values[a, k])}
             for a, f in enumerate(sweep["fill"].values) for b, n in enumerate(sweep["acting_cells"].values)
             for k, m in enumerate(sweep["mode"].values)]
    errors = [{"acting_cells": float(n), "mean_abs_error": _num(error["mean_abs_error"].values[b]),
               "max_abs_error": _num(error["max_abs_error"].values[b]), "count": int(error["count"].values[b])}
              for b, n in enumerate(error["acting_cells"].values)]
    matches = [{"fill": float(f), "mode": int(m), "label": labels[k],
                "acting_cells": _num(match["acting_cells"].values[a, k]),
                "acting_fraction": _num(match["acting_fraction"].values[a, k]),
                "status": str(match["status"].values[a, k])}
               for a, f in enumerate(match["fill"].values) for k, m in enumerate(match["mode"].values)]
    attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in sweep.attrs.items()
             if isinstance(v, (int, float, str, np.integer, np.floating))}
    return {"study": "representation", "part": "l1 acting cells", **attrs, "target": "exp", "cases": cases,
            "errors": errors, "match": matches}


def representation_figure(sweep):
    """L1 damping vs acting cells per mode and fill (log-log); Table 5's experiment dashed."""
    fig = Figure(figsize=(7.2, 4.8), layout="constrained")
    ax = fig.subplots()
    z = sweep["damping_ratio"].transpose("fill", "acting_cells", "mode").values
    n = sweep["acting_cells"].values
    pos = n > 0
    styles = ("-", "--", "-.", ":")
    for k, lab in enumerate(sweep["label"].values):
        for a, f in enumerate(sweep["fill"].values):
            ax.plot(n[pos], z[a, pos, k], styles[a % 4], color=f"C{k}", marker="o", ms=3,
                    label=f"{lab}, fill {f:g}")
            ax.axhline(float(sweep["exp"].values[a, k]), color=f"C{k}", ls=styles[a % 4], lw=0.6, alpha=0.6)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"cells acting on the plate (of {sweep.attrs['cells_per_patch']})")
    ax.set_ylabel("L1 damping ratio (1)")
    ax.set_title(f"L1 damping vs acting cells at {sweep.attrs['base_accel_g']:g} g base "
                 "(thin lines: Table 5 experiment)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=3)
    return fig
