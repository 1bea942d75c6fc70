"""The names and defaults the command-line parsers offer, without importing the libraries.

``hcdamp --help`` builds every subcommand's parser; importing the modules that own
these names would load numpy, scipy, xarray and the report stack (3.6 s, 320 MB) just
to list choices.  They are repeated here, and ``tests/validation/test_cli_start.py`` checks
each against its owner, so a name added there and forgotten here fails a test.
"""

#: ema.frf.ESTIMATORS
FRF_ESTIMATORS = ("H1", "H2", "Hv")
#: ema.frftype.TYPES (keys)
FRF_TYPES = ("transmissibility", "accelerance", "mobility", "receptance")
#: ema.modal.METHODS
EMA_METHODS = ("lscf", "half-power", "circle")
#: expansion.expand.METHODS
EXPANSION_METHODS = ("auto", "ems", "serep", "static")
#: dem.particles.contact.CONTACT_MODELS (= dem.coupling.scene.CONTACT_MODELS)
CONTACT_MODELS = ("coulomb", "mindlin")
#: validation.simulate.FIDELITIES
SIMULATE_FIDELITIES = ("auto", "L0", "L1", "L2")
#: validation.likeforlike.ESTIMATORS
SIMULATE_ESTIMATORS = ("half-power", "circle", "lscf", "linearised")
#: validation.sweep.FIDELITIES
SWEEP_FIDELITIES = ("L0", "L1", "L1-2h", "L2", "auto")
#: dem.coupling.surrogate.PAPER_FILLS
PAPER_FILLS = (0.5, 0.639, 0.75, 0.861, 0.944, 1.0)
#: validation.demo.NOISE
DEMO_NOISE = 0.02
#: validation.calibration.forward.ESTIMATORS
CALIBRATION_ESTIMATORS = ("half-power", "half-power-peak", "linearised")
