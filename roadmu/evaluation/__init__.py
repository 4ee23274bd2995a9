"""How good the estimates are: scoring runs against the true road mu, and the studies built on it.

Modules, one concern each:

- :mod:`.metrics`         the paper's bands, outliers, MAE, eq. 6 and time to band
- :mod:`.scoring`         which samples of a braking run are scored, and the run's score
- :mod:`.catalogue`       the catalogue's closed-loop runs scored per estimator variant, eq. 6 pooled
- :mod:`.transfer`        the foreign-vehicle suite (vehicles not seen in training) scored
- :mod:`.paper_results`   the paper's Tables 3-7 as data (paper_results.toml)
- :mod:`.summary`         key figures of a recorded braking run
- :mod:`.replay`          a recorded trace replayed through the estimator FMU and summarised
- :mod:`.regression`      golden results of the estimator FMU and the tube comparison
- :mod:`.step_dependence` how much the estimate depends on the communication step
"""

__all__ = [
    "catalogue",
    "metrics",
    "paper_results",
    "regression",
    "replay",
    "scoring",
    "step_dependence",
    "summary",
    "transfer",
]
