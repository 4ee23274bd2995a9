"""Scoring the catalogue's closed-loop runs per estimator variant, and pooling eq. 6 as Tables 6-7 need.

Each run of roadmu.cosim.batch holds every estimator variant's estimates (roadmu.cosim.variants: the network per
input set, keys 4, 5, 6, and the model-based reference, key "model_based"); roadmu.evaluation.scoring scores one
(run, variant) pair. The eq. 6 correlation of one run is undefined wherever the true mu under a
wheel is constant (every run but the jump), so it is pooled, per wheel and variant, over the
scored samples of the normal-braking runs (kinds normal and cycles: Figs. 7-14, Table 6) and of the
extreme runs (kinds abs, jump and split: Figs. 16-19, Table 7).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from roadmu.cosim.variants import VariantKey, estimator_column
from roadmu.evaluation.scoring import WHEELS, RunScore, RunTrace, pooled_correlation, score_run
from roadmu.scenarios import Scenario

POOLS = {"normal": ("normal", "cycles"), "extreme": ("abs", "jump", "split")}
POOL_TITLES = {
    "normal": "normal braking (kinds normal + cycles: Figs. 7-14, Table 6)",
    "extreme": "extreme runs (kinds abs + jump + split: Figs. 16-19, Table 7)",
}


def run_trace(record: np.ndarray, key: VariantKey) -> RunTrace:
    """The signals of a roadmu.cosim.batch record that score the estimates of variant ``key``."""
    return RunTrace(
        time=record["time"],
        vx=record["vx"],
        pressure={w: record[f"p_{w}"] for w in WHEELS},
        truth={w: record[f"mu_{w}"] for w in WHEELS},
        estimate={w: record[estimator_column(key, f"mu_hat_{w}")] for w in WHEELS},
        valid={w: record[estimator_column(key, f"mu_valid_{w}")] for w in WHEELS},
    )


@dataclass
class Evaluation:
    """Scores of every (scenario, variant) and the pooled eq. 6 per (pool, variant).

    ``estimators`` are the variant keys (roadmu.cosim.variants); ``pooled[(pool, key)][wheel]`` is
    (coefficient or None, samples).
    """

    scenarios: list[Scenario]
    estimators: tuple[VariantKey, ...]
    scores: dict[tuple[str, VariantKey], RunScore]
    pooled: dict[tuple[str, VariantKey], dict[str, tuple[float | None, int]]]

    @property
    def input_sets(self) -> tuple[int, ...]:
        """The network's input sets among the variants."""
        return tuple(k for k in self.estimators if isinstance(k, int))

    def as_dict(self) -> dict:
        """Every figure as plain data (shares in [0, 1], times in s, None where undefined)."""

        def score(s) -> dict:
            return {"samples": s.samples, "outlier_share": _finite(s.outlier_share), "mae": _finite(s.mae)}

        runs = {}
        for scenario in self.scenarios:
            runs[scenario.name] = {"kind": scenario.kind, "paper": scenario.paper, "estimators": {}}
            for n in self.estimators:
                run = self.scores[(scenario.name, n)]
                runs[scenario.name]["estimators"][str(n)] = {
                    "all_wheels": score(run.overall),
                    "valid_only": score(run.valid_overall),
                    "by_surface": {k: score(v) for k, v in run.by_surface.items()},
                    "by_side": {k: score(v) for k, v in run.by_side.items()},
                    "brakings": [{"onset": b.onset, "v0": b.v0} for b in run.brakings],
                    "worst_time_to_band": run.worst_time_to_band,
                    "worst_first_in_band": run.worst_first_in_band,
                    "wheels": {
                        w: {
                            **score(ws.score),
                            "valid_only": score(ws.valid_score),
                            "coverage": _finite(ws.coverage),
                            "time_to_band": ws.time_to_band,
                            "time_to_follow": ws.time_to_follow,
                            "first_in_band": ws.first_in_band,
                            "first_follow": ws.first_follow,
                            "correlation": ws.correlation,
                        }
                        for w, ws in run.wheels.items()
                    },
                }
        pooled = {
            f"{pool}/{n}": {w: {"correlation": c, "samples": k} for w, (c, k) in values.items()}
            for (pool, n), values in self.pooled.items()
        }
        return {"estimators": [str(k) for k in self.estimators], "runs": runs, "pooled_correlation": pooled}


def _finite(value: float) -> float | None:
    return None if value is None or not np.isfinite(value) else float(value)


def evaluate_records(
    scenarios: Sequence[Scenario], records: Mapping[str, np.ndarray], estimators: Sequence[VariantKey]
) -> Evaluation:
    """Score every scenario's record for every estimator variant and pool eq. 6 by kind."""
    estimators = tuple(estimators)
    scores = {(s.name, n): score_run(run_trace(records[s.name], n)) for s in scenarios for n in estimators}
    pooled = {}
    for pool, kinds in POOLS.items():
        members = [s.name for s in scenarios if s.kind in kinds]
        if members:
            for n in estimators:
                pooled[(pool, n)] = pooled_correlation(scores[(name, n)] for name in members)
    return Evaluation(list(scenarios), estimators, scores, pooled)
