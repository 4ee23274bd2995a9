"""The road-friction estimator of the paper's section II (eq. 1-5), in pure numpy.

Two names, one package: the host imports it as ``roadmu.estimator`` (a subpackage of the installed
roadmu), while the FrictionEstimator FMU carries a copy in its resources as the top-level package
``roadmu_estimator``, which must import where roadmu is not installed; hence modules here use
relative imports and numpy only, and roadmu imports shared constants from here, never the reverse.

Modules, one concern each:

- :mod:`.inputs`    plausibility checks of the raw signals (bad-input handling)
- :mod:`.features`  eq. 1-4: braking detection, window, circular buffers, batch ``compute_features``
- :mod:`.network`   eq. 5: the 4-layer MLP, its ``.npz`` weight files with their normalisation maxima
- :mod:`.road_class` road classes of the paper (ice, snow, asphalt) from a friction estimate
- :mod:`.per_wheel` what both per-step estimators share: outputs, validity, fault messages, state
- :mod:`.estimator` the whole per-step estimator the FMU wraps
- :mod:`.model_based` the model-based reference estimator (FrictionEstimatorModelBased FMU)
- :mod:`.calibration`, :mod:`.domain`, :mod:`.physics`, :mod:`.tyre_fit` the vehicle calibration,
  the weights' training domain, the wheel-spin balance and the Burckhardt fit they use
- :mod:`.state`     copyable state snapshots (FMU get/set state)
"""
