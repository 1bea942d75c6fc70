"""JSON document, text table and figure of :func:`hcdamp.validation.studies.hypotheses.score_hypotheses`."""

import numpy as np


def _num(x):
    """A float for JSON, None for NaN (no number)."""
    x = float(x)
    return x if np.isfinite(x) else None


def hypotheses_doc(ds, table, hypotheses):
    """The study's JSON document: hypotheses, protocol, score table and every value with its reason.

    Parameters
    ----------
    ds : xarray.Dataset
        :func:`~hcdamp.validation.studies.hypotheses.score_hypotheses` output.
    table : xarray.Dataset
        :func:`~hcdamp.validation.studies.hypotheses.hypothesis_table` output.
    hypotheses : sequence of Hypothesis
        The scored hypotheses (in ``ds``'s order).
    """
    hyps = [{"name": h.name, "title": h.title, "statement": h.statement, "change": h.change,
             "base_accel_g": h.base_accel_g, "acting_fraction": h.acting_fraction, "contact": h.contact,
             "acting_cells": _num(ds["acting_cells"].sel(hypothesis=h.name))} for h in hypotheses]
    rows = [{"hypothesis": str(h), "estimator": str(e), "target": str(t),
             "mean_abs_error": _num(table["mean_abs_error"].sel(hypothesis=h, estimator=e, target=t)),
             "max_abs_error": _num(table["max_abs_error"].sel(hypothesis=h, estimator=e, target=t)),
             "count": int(table["count"].sel(hypothesis=h, estimator=e, target=t)),
             "missing": int(table["missing"].sel(hypothesis=h, estimator=e, target=t))}
            for h in table["hypothesis"].values for t in table["target"].values for e in table["estimator"].values]
    values = []
    for h in ds["hypothesis"].values:
        for fill in ds["fill"].values:
            for m, lab in zip(ds["mode"].values, ds["label"].values):
                cell = ds.sel(hypothesis=h, fill=fill, mode=m)
                values.append({"hypothesis": str(h), "fill": float(fill), "label": str(lab),
                               "exp": _num(cell["exp"]), "comp": _num(cell["comp"]),
                               "frequency_hz": _num(cell["frequency"]), "peak_T": _num(cell["peak_T"]),
                               "peak_T_bare": _num(cell["peak_T_bare"]),
                               "damping": {str(e): _num(cell["damping_ratio"].sel(estimator=e))
                                           for e in ds["estimator"].values},
                               "reason": {str(e): str(cell["reason"].sel(estimator=e).values)
                                          for e in ds["estimator"].values
                                          if str(cell["reason"].sel(estimator=e).values)}})
                if "identification_spread" in cell:  # the identification uncertainty of the value
                    values[-1]["identification_spread"] = _num(cell["identification_spread"])
                    values[-1]["identification_spread_relative"] = _num(cell["identification_spread_relative"])
                    if values[-1]["identification_spread"] is None:
                        values[-1]["identification_spread_reason"] = str(cell["spread_reason"].values)
    return {"study": "hypotheses", "part": "l1", "protocol": dict(ds.attrs), "hypotheses": hyps, "table": rows,
            "values": values}


def hypotheses_lines(doc):
    """Text table: mean and worst |error| per hypothesis and estimator, vs exp and vs comp."""
    ests = list(dict.fromkeys(r["estimator"] for r in doc["table"]))
    pct = lambda v: "     -" if v is None else f"{100 * v:6.0f}"  # noqa: E731
    lines = ["mean / worst |error| %, (n scored, n without a number)"]
    for target, what in (("exp", "vs Table 5 experiment (12 values)"), ("comp", "vs the paper's DEM (24 values)")):
        lines.append(f"{what}:")
        lines.append(f"{'hypothesis':>11} " + " ".join(f"{e:>22}" for e in ests))
        for h in doc["hypotheses"]:
            cells = []
            for e in ests:
                r = next(x for x in doc["table"] if x["hypothesis"] == h["name"] and x["estimator"] == e
                         and x["target"] == target)
                cells.append(f"{pct(r['mean_abs_error'])}/{pct(r['max_abs_error'])} ({r['count']:2d},{r['missing']:2d})")
            lines.append(f"{h['name']:>11} " + " ".join(f"{c:>22}" for c in cells))
    spreads = [v for v in doc["values"] if v.get("identification_spread_relative") is not None]
    if spreads:
        lines.append("largest identification spread (max - min of half-power, circle, LSCF; over their median):")
        for h in doc["hypotheses"]:
            own = [v for v in spreads if v["hypothesis"] == h["name"]]
            if own:
                v = max(own, key=lambda v: v["identification_spread_relative"])
                lines.append(f"{h['name']:>11} {v['identification_spread']:.4f} "
                             f"({100 * v['identification_spread_relative']:.0f}%) at fill {v['fill']:g} {v['label']}")
    return lines


def hypotheses_figure(table):
    """Mean |error| against the experiment per hypothesis (groups) and estimator (bars)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    hyps = list(table["hypothesis"].values)
    ests = list(table["estimator"].values)
    x = np.arange(len(hyps))
    width = 0.8 / len(ests)
    for ax, target in zip(axes, ("exp", "comp")):
        for j, e in enumerate(ests):
            v = 100 * table["mean_abs_error"].sel(estimator=e, target=target).values
            ax.bar(x + (j - (len(ests) - 1) / 2) * width, np.nan_to_num(v), width, label=e)
        ax.set_xticks(x, hyps)
        ax.set_yscale("log")
        ax.set_title(f"L1 vs Table 5 {'experiment' if target == 'exp' else 'paper DEM'}")
        ax.set_ylabel("mean |error| %")
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return fig
