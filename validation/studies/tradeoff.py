"""Speed versus accuracy of the EMA methods: damping error against CPU time over their knobs.

The reference is exact: an :func:`hcdamp.ema.synth.simulate_sweep` recording of the synth's
default modal model (the paper's four excited modes with Table 3's damping, plus six
weak ones) with white measurement noise.  For each FRF resolution and segment overlap
the FRF is estimated once and every method identifies the modes in the band; a case's
cost is the FRF's CPU time plus the method's, its error the mean relative damping error
over the four excited modes (a mode not found counts as a 100% error, so a method cannot
look accurate by dropping modes).  Each resolution's FFT is planned once before timing
(pyfftw wisdom), so a case's cost is the steady-state cost.
"""

import time
import warnings

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from hcdamp.data import load_bare_modes
from hcdamp.data.errors import InputError
from hcdamp.ema.frf import estimate_frf
from hcdamp.ema.modal import METHODS, identify
from hcdamp.ema.synth import default_modes, simulate_sweep
from hcdamp.validation.pipeline import damping_error
from hcdamp.validation.report.figures import mark_pareto, pareto_front

def ema_tradeoff(resolutions=(1.0, 0.5, 0.25), overlaps=(0.5, 2 / 3), methods=METHODS, duration_s=60.0,
                 noise=0.02, seed=0, band_hz=(100.0, 990.0), progress=None):
    """Damping error and CPU time of every (method, resolution, overlap) on an exact virtual sweep.

    Parameters
    ----------
    resolutions : sequence of float
        FRF line spacings, Hz.
    overlaps : sequence of float
        Segment overlap fractions.
    methods : sequence of str
        Identification methods.
    duration_s : float
        Sweep length (10 -> 1000 Hz), s.
    noise : float
        Measurement noise, fraction of channel RMS.
    seed : int
    band_hz : (float, float)
        Identification band, Hz.
    progress : callable, optional
        Called with a label per case.

    Returns
    -------
    xarray.Dataset
        Over ``case``: ``method``, ``resolution_hz``, ``overlap``, ``cpu_s`` (FRF + method,
        s), ``damping_error`` (1), ``found`` (of the 4 reference modes), ``warning``;
        attrs describe the reference; ``pareto`` marks the cases on the front (among those
        that found every reference mode).
    """
    step = progress or (lambda label: None)
    truth = default_modes()
    ref = truth.where(truth["label"].isin(list(load_bare_modes()["label"].values)), drop=True)
    rec = simulate_sweep(truth, duration=duration_s, noise=noise, seed=seed)
    rows = []
    for res in resolutions:
        for ov in overlaps:
            step(f"FRF {res:g} Hz, overlap {ov:.3g}")
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                estimate_frf(rec.isel(time=slice(0, 4 * int(rec.attrs["fs"] / res))), resolution=res, overlap=ov)
                caught.clear()  # the warm-up plans the FFT (pyfftw wisdom): not part of a case's cost
                t = time.process_time()
                frf = estimate_frf(rec, resolution=res, overlap=ov)
                cpu_frf = time.process_time() - t
            frf_notes = [str(w.message) for w in caught]
            for m in methods:
                step(f"{m} at {res:g} Hz, overlap {ov:.3g}")
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    t = time.process_time()
                    try:
                        modes = identify(frf, m, band_hz)
                        failure = []
                    except (InputError, np.linalg.LinAlgError) as exc:  # the method broke: that is a result here
                        modes = xr.Dataset({"frequency": ("mode", []), "damping_ratio": ("mode", [])})
                        failure = [f"{m} failed: {exc.__class__.__name__}: {exc}"]
                    cpu = time.process_time() - t
                err, found = damping_error(modes, ref)
                notes = frf_notes + failure + [str(w.message) for w in caught]
                rows.append((m, res, ov, cpu_frf + cpu, err, found, "; ".join(notes)))
    cols = list(zip(*rows))
    ds = xr.Dataset(
        {"method": ("case", list(cols[0])), "resolution_hz": ("case", np.asarray(cols[1]), {"units": "Hz"}),
         "overlap": ("case", np.asarray(cols[2])), "cpu_s": ("case", np.asarray(cols[3]), {"units": "s"}),
         "damping_error": ("case", np.asarray(cols[4]), {"units": "1"}), "found": ("case", np.asarray(cols[5])),
         "warning": ("case", list(cols[6]))},
        coords={"case": np.arange(len(rows))},
        attrs={"reference": "ema.synth default modes (Table 3), exact linear sweep 10-1000 Hz",
               "duration_s": duration_s, "noise": noise, "seed": seed, "band_hz": list(band_hz)},
    )
    # A case that lost a reference mode (or failed) is not a trade-off anyone would choose: off the front.
    complete = ds["found"].values == ref.sizes["mode"]
    front = np.zeros(len(rows), bool)
    front[pareto_front(ds["cpu_s"].values, np.where(complete, ds["damping_error"].values, np.nan))] = True
    ds["pareto"] = ("case", front)
    return ds


def tradeoff_figure(ds):
    """CPU time vs damping error of the cases, coloured by method, Pareto front marked."""
    fig = Figure(figsize=(7.2, 4.8), layout="constrained")
    ax = fig.subplots()
    markers = {r: mk for r, mk in zip(sorted(set(ds["resolution_hz"].values)), "osD^v<>")}
    for i, m in enumerate(dict.fromkeys(ds["method"].values)):
        sel = ds["method"].values == m
        for r, mk in markers.items():
            s = sel & (ds["resolution_hz"].values == r)
            if s.any():
                ax.scatter(ds["cpu_s"].values[s], 100 * ds["damping_error"].values[s], marker=mk, color=f"C{i}",
                           s=40, label=f"{m}, Δf = {r:g} Hz")
    mark_pareto(ax, ds["cpu_s"].values, 100 * ds["damping_error"].values, ds["pareto"].values)
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}" if str(f"{v:g}")[0] in "25" else ""))
    ax.set_xlabel("CPU time, FRF + identification (s)")
    ax.set_ylabel("mean |damping error| of the 4 excited modes (%)")
    ax.set_title(f"EMA speed vs accuracy ({ds.attrs['duration_s']:g} s sweep, {ds.attrs['noise']:.0%} noise)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return fig
