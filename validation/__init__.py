"""validation: the command line, the test-vs-model report and the studies (the top layer).

Entry points for a script (loaded on first use, :mod:`hcdamp.data._lazy`):

- :func:`run_demo` (demo): the whole virtual test, recording to report, as ``hcdamp demo``;
- :func:`run_fidelity` (simulate): a scene at L0, L1 or L2 with its modes named, as ``hcdamp simulate``;
- :func:`load_test`, :func:`report_from_files` (pipeline): a test file's FRFs; the report of a
  test against a model, as ``hcdamp report``; :class:`Settings`;
- :func:`write_report` (report): the report folder (HTML, JSON) of assembled inputs;
- :func:`run_sweep`, :func:`table5_study` (sweep): fill-fraction sweeps, the paper's Table 5;
- :func:`main` (cli): the ``hcdamp`` command line.
"""

from hcdamp.data._lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "cli": ["main"],
    "demo": ["run_demo"],
    "pipeline": ["Settings", "load_test", "report_from_files"],
    "report": ["write_report"],
    "simulate": ["run_fidelity"],
    "sweep": ["run_sweep", "table5_study"],
})
