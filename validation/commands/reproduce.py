"""``hcdamp reproduce table4|table5``: our numbers beside the paper's, with errors."""

import math

from hcdamp.data.jsonio import dumps as _json_dumps


def register(subparsers):
    """Add ``hcdamp reproduce``."""
    p = subparsers.add_parser("reproduce", help="the paper's Table 4 (frequencies) or Table 5 (damping vs fill) "
                                                "beside ours")
    p.add_argument("table", choices=("table4", "table5"), help="which table")
    p.add_argument("--mesh", default="56x52", help="plate mesh for table4 (default 56x52)")
    p.add_argument("--fill", type=float, nargs="+", default=None, metavar="F",
                   help="fill fractions for table5 (default Table 5's: 0 0.5 0.639 0.75 0.861 0.944 1)")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.set_defaults(func=run)


def _num(v, digits=4):
    v = float(v)
    return round(v, digits) if math.isfinite(v) else None


def _fmt(v, spec):
    """Format a number by `spec` ("9.1f"), or a dash of the same width for None."""
    return format("-", ">" + spec.split(".")[0]) if v is None else format(v, spec)


def run(args):
    """Print the comparison (text table, or JSON with --json)."""
    from hcdamp.validation.studies.reproduce import table4, table5  # heavy (plate, maps): not at `hcdamp --help`

    if args.table == "table4":
        ds = table4(mesh=args.mesh)
        rows = [{"mode": int(m), "label": str(lab), "ansys_hz": _num(a, 2), "test_hz": _num(t, 2), "ours_hz": _num(o, 2),
                 "error_vs_ansys_percent": _num(ea, 2), "error_vs_test_percent": _num(et, 2)}
                for m, lab, a, t, o, ea, et in zip(ds["mode"].values, ds["label"].values, ds["ansys"].values,
                                                   ds["test"].values, ds["ours"].values,
                                                   ds["error_vs_ansys_percent"].values,
                                                   ds["error_vs_test_percent"].values)]
        doc = {"table": "table4", "mesh": ds.attrs["mesh"], "source": ds.attrs["source"],
               "unpaired_labels": [str(u) for u in ds.attrs["unpaired"]], "cpu_s": round(ds.attrs["cpu_s"], 3),
               "modes": rows}
        if args.json:
            print(_json_dumps(doc))
            return 0
        print(f"Table 4: built-in plate ({doc['mesh']}) vs ANSYS and test, paired by shape label")
        print(f"{'mode':>4} {'label':>6} {'ANSYS Hz':>9} {'test Hz':>8} {'ours Hz':>8} {'vs ANSYS %':>10} "
              f"{'vs test %':>9}")
        for r in rows:
            print(f"{r['mode']:>4} {r['label']:>6} {_fmt(r['ansys_hz'], '9.1f')} {_fmt(r['test_hz'], '8.1f')} "
                  f"{_fmt(r['ours_hz'], '8.1f')} {_fmt(r['error_vs_ansys_percent'], '10.2f')} "
                  f"{_fmt(r['error_vs_test_percent'], '9.2f')}")
        print(f"our modes without an ANSYS counterpart: {', '.join(doc['unpaired_labels']) or 'none'}")
        return 0
    ds = table5(fills=args.fill)
    rows = []
    for i, fill in enumerate(ds["fill_fraction"].values):
        for k, lab in enumerate(ds["label"].values):
            rows.append({"fill_fraction": float(fill), "label": str(lab), "exp": _num(ds["exp"].values[i, k]),
                         "comp": _num(ds["comp"].values[i, k]), "ours": _num(ds["ours"].values[i, k]),
                         "ours_frequency_hz": _num(ds["frequency"].values[i, k], 2),
                         "error_vs_exp_percent": _num(ds["error_vs_exp_percent"].values[i, k], 1),
                         "error_vs_comp_percent": _num(ds["error_vs_comp_percent"].values[i, k], 1)})
    doc = {"table": "table5", "source": ds.attrs["source"], "paper": ds.attrs["paper"],
           "notes": {str(f): str(n) for f, n in zip(ds["fill_fraction"].values, ds["note"].values) if n},
           "rows": rows}
    if args.json:
        print(_json_dumps(doc))
        return 0
    print(f"Table 5: damping ratios, {doc['source']}")
    print(f"{'fill':>6} {'mode':>6} {'exp':>7} {'comp':>7} {'ours':>7} {'vs exp %':>9} {'vs comp %':>9}")
    for r in rows:
        print(f"{r['fill_fraction']:6.3f} {r['label']:>6} {_fmt(r['exp'], '7.4f')} {_fmt(r['comp'], '7.4f')} "
              f"{_fmt(r['ours'], '7.4f')} {_fmt(r['error_vs_exp_percent'], '9.1f')} "
              f"{_fmt(r['error_vs_comp_percent'], '9.1f')}")
    for f, n in doc["notes"].items():
        print(f"note (fill {f}): {n}")
    return 0
