"""Calibration of the L1 particle model on measured damping, and calibrated predictions.

* :mod:`.parameters` - the declared parameters (physical meaning, bounds) and how each
  enters the L1 forward model (a transform of the describing-function maps, a factor on
  the drive);
* :mod:`.forward` - the forward model: L1 on a scene with the parameters applied, read by
  a like-for-like estimator;
* :mod:`.posterior` - exact grid posterior (quadrature on a bounded grid, the unknown
  log-scatter marginalised) and posterior-predictive quantiles;
* :mod:`.calfile` - the measured-damping file (``--test``) and the CAL.json schema;
* :mod:`.measured` - measured damping identified from a configuration's FRF files, read
  with the protocol exactly as the model is;
* :mod:`.run` - calibration with leave-one-configuration-out cross-validation, and the
  calibrated prediction for any scene (``hcdamp simulate --calibration``).
"""
