"""Training the eq. 5 networks (imported as ``roadmu.training``; torch only where a network is fitted).

- :mod:`.fleet`        the training fleet (fleet.toml): vehicles drawn, seeded, over ranges
- :mod:`.grid`         the training grid (grid.toml) expanded into catalogue-format scenarios
- :mod:`.dataset`      the training rows of the grid's runs, cached under a content key
- :mod:`.dataset_runs` one grid run's rows, and the runs spread over local processes or Ray
- :mod:`.config`       the training settings (config.toml), readable without torch
- :mod:`.model`        the network in torch and its export to the numpy weight file
- :mod:`.train`        fitting the networks of every input set
- :mod:`.export`       the weight files and model card written into the estimator's resources
"""

__all__ = ["config", "dataset", "dataset_runs", "export", "fleet", "grid", "model", "train"]
