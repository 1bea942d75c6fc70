"""Start time of the command line: ``hcdamp --help`` and each ``hcdamp SUB --help``, beside ``python -c pass``.

Each command runs in a fresh interpreter (``python -m hcdamp.validation.cli ...``, the console
script's code path without the entry-point shim); the figure is the median wall time of
`--repeat` runs, and its ratio to the median of ``python -c pass`` on the same machine
at the same moment (the ratio is what carries over to another machine).  Also the
peak resident memory (ru_maxrss of the child) of ``hcdamp --help``.

Targets: ``hcdamp --help`` <= 0.3 s, each ``hcdamp SUB --help`` <= 0.5 s.

Bytecode: an installed package has its ``.pyc`` files; an environment with
``PYTHONDONTWRITEBYTECODE=1`` recompiles every module at each start.  By default the
children run with bytecode caching allowed and one untimed warm-up run each (as
installed); ``--no-bytecode`` measures the recompiling case.

Run:  python tests/bench/bench_cli_start.py [--repeat 5] [--no-bytecode]
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time


ENV = dict(os.environ)


def _wall(argv, repeat):
    times, rss = [], 0
    subprocess.run([sys.executable, *argv], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV,
                   check=False)  # warm-up: bytecode written, files in the page cache
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, *argv], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV,
                       check=False)
        times.append(time.perf_counter() - t)
        rss = max(rss, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
    return statistics.median(times), rss


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-bytecode", action="store_true", help="children recompile every module (no .pyc)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.no_bytecode:
        ENV["PYTHONDONTWRITEBYTECODE"] = "1"
    else:
        ENV.pop("PYTHONDONTWRITEBYTECODE", None)
    from hcdamp.validation.cli import command_names

    base, _ = _wall(["-c", "pass"], args.repeat)
    rows = []
    top, rss = _wall(["-m", "hcdamp.validation.cli", "--help"], args.repeat)
    rows.append({"command": "hcdamp --help", "median_s": top, "ratio_to_python": top / base,
                 "target_s": 0.3, "max_rss_mb": rss / 1024})
    for name in command_names():
        t, _ = _wall(["-m", "hcdamp.validation.cli", name, "--help"], args.repeat)
        rows.append({"command": f"hcdamp {name} --help", "median_s": t, "ratio_to_python": t / base, "target_s": 0.5})
    if args.json:
        print(json.dumps({"python_c_pass_s": base, "repeat": args.repeat, "rows": rows}))
        return
    print(f"python -c pass: {base:.3f} s (median of {args.repeat}; bytecode {'off' if args.no_bytecode else 'on'})")
    print(f"{'command':<28} {'median s':>9} {'x python':>9} {'target s':>9}")
    for r in rows:
        flag = "" if r["median_s"] <= r["target_s"] else "  over target"
        print(f"{r['command']:<28} {r['median_s']:9.3f} {r['ratio_to_python']:9.2f} {r['target_s']:9.1f}{flag}")
    print(f"hcdamp --help peak RSS: {rows[0]['max_rss_mb']:.0f} MB (children's max)")


if __name__ == "__main__":
    main()
