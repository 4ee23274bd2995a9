"""``roadmu evaluate``: tables, figures and report on a subset of the catalogue; the paper's numbers
as data and beside ours; eq. 6 pooled by kind."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO_ROOT, run_evaluate

from roadmu.cosim.batch import estimator_column
from roadmu.estimator.estimator import INPUT_SETS
from roadmu.evaluation.catalogue import POOLS, evaluate_records
from roadmu.evaluation.paper_results import figure_of, load_paper_results
from roadmu.evaluation.scoring import WHEELS
from roadmu.report.markdown import ReportContext, render_report
from roadmu.report.tables import correlation_rows, outlier_rows
from roadmu.scenarios import get_scenario, load_catalogue

SUBSET = ("asphalt_50", "split_25")  # one normal-braking and one extreme run, 10.5 s simulated


def test_evaluate_writes_tables_figures_and_report(fmu_dir, tmp_path):
    out = tmp_path / "report"
    result = run_evaluate(fmu_dir, out, "--scenarios", ",".join(SUBSET))
    assert result.returncode == 0, result.stderr
    assert "wall time" in result.stdout
    report = (out / "report.md").read_text()
    for name in SUBSET:
        assert (out / "figures" / f"{name}.png").stat().st_size > 10_000
        assert f"](figures/{name}.png)" in report
    for n, heading in (
        (4, "4-input classifier"),
        (5, "5-input classifier"),
        (6, "6-input classifier"),
        ("model-based", "model-based reference estimator"),
    ):
        assert f"## Outliers, {heading}" in report
        with (out / f"outliers_{n}{'-input' if isinstance(n, int) else ''}.csv").open() as stream:
            rows = list(csv.DictReader(stream))
        assert [row["run"] for row in rows] == list(SUBSET)
    assert "## Every estimator side by side" in report
    assert "| asphalt_50 | 7 |" in report and "32 (left) / 25 (right)" in report  # the paper beside ours
    assert "## Targets (6-input classifier, the paper's)" in report
    assert "## Targets (7-input classifier, the FMU's default)" in report
    # How each shipped file was trained, from the model card inside the FMU.
    card = json.loads((REPO_ROOT / "fmu_src/estimator/weights/model_card.json").read_text())
    for name, entry in card["files"].items():
        assert (
            f"- `{name}`: {entry['epochs']} epochs, {entry['loss']} error, target: {entry['target']}"
            in report
        )
    scores = json.loads((out / "scores.json").read_text())
    assert set(scores["runs"]) == set(SUBSET)
    assert set(scores["pooled_correlation"]) == {
        f"{pool}/{n}" for pool in POOLS for n in (*INPUT_SETS, "model_based")
    }
    model_based = scores["runs"]["asphalt_50"]["estimators"]["model_based"]["all_wheels"]
    assert model_based["samples"] > 0 and 0.0 <= model_based["outlier_share"] <= 1.0


def test_the_paper_tables_are_transcribed_and_every_run_has_its_figure():
    paper = load_paper_results()
    assert paper.outliers[7] == {4: 38.0, 5: 25.0, 6: 23.0}  # Table 3
    assert paper.outliers[10] == {4: 17.0, 5: 0.0, 6: 5.0}
    assert paper.outliers[13] == {6: 8.0}  # Table 4
    assert paper.outliers[18] == {6: {"high": 31.0, "low": 22.0}}  # Table 5
    assert paper.outliers[19] == {6: {"left": 32.0, "right": 25.0}}
    assert paper.correlation[14] == {"fl": 95.0, "fr": 93.0, "rl": 92.0, "rr": 93.0}  # Table 6
    assert paper.correlation[19] == {"fl": 70.0, "fr": 72.0, "rl": 78.0, "rr": 75.0}  # Table 7
    assert paper.time_to_band == (0.25, 0.36)
    for scenario in load_catalogue().values():
        figure = figure_of(scenario.paper)
        assert figure in paper.outliers and figure in paper.correlation, scenario.name
        assert paper.outliers[figure].get(6) is not None


def _record(name: str, estimate: float, rng: np.random.Generator) -> np.ndarray:
    """A synthetic roadmu.cosim.batch record of catalogue run ``name``: braking from V0 to standstill."""
    scenario = get_scenario(name)
    time = np.arange(0.0, scenario.duration, 0.01)
    onset = scenario.brake_start
    vx = np.where(time < onset, scenario.v0, np.maximum(scenario.v0 - 6.0 * (time - onset), 0.0))
    columns = ["time", "vx", *(f"p_{w}" for w in WHEELS), *(f"mu_{w}" for w in WHEELS)]
    columns += [estimator_column(6, f"{o}_{w}") for o in ("mu_hat", "mu_valid") for w in WHEELS]
    record = np.zeros(time.size, dtype=[(c, float) for c in columns])
    record["time"], record["vx"] = time, vx
    for w in WHEELS:
        side = "mu_left" if w.endswith("l") else "mu_right"
        record[f"p_{w}"] = np.where(time >= onset, 50.0, 0.0)
        record[f"mu_{w}"] = scenario.parameters[side]
        record[estimator_column(6, f"mu_hat_{w}")] = estimate + rng.normal(0, 0.05, time.size)
        record[estimator_column(6, f"mu_valid_{w}")] = 1.0
    return record


def test_outlier_and_correlation_tables_set_the_paper_beside_ours():
    rng = np.random.default_rng(5)
    names = ["asphalt_50", "ice_30", "split_25", "abs_ice_50"]
    records = {n: _record(n, e, rng) for n, e in zip(names, (0.9, 0.1, 0.5, 0.1), strict=True)}
    evaluation = evaluate_records([get_scenario(n) for n in names], records, (6,))
    paper = load_paper_results()
    rows = {row["run"]: row for row in outlier_rows(evaluation, 6, paper)}
    assert rows["asphalt_50"]["paper"] == "23" and rows["ice_30"]["paper"] == "0"
    assert rows["split_25"]["paper"] == "32 (left) / 25 (right)"
    assert "left" in rows["split_25"]["all wheels"] and "right" in rows["split_25"]["all wheels"]
    normal = correlation_rows(evaluation, "normal", paper)
    assert [row["paper Fig. 7"] for row in normal] == ["0.87", "0.88", "0.87", "0.89"]
    assert "paper Fig. 11" in normal[0] and "paper Fig. 12" not in normal[0]  # only the runs evaluated
    # Pooled over asphalt_50 and ice_30: defined although each run's truth is constant.
    assert evaluation.pooled[("normal", 6)]["fl"][0] == pytest.approx(
        np.corrcoef(
            *(
                np.concatenate([evaluation.scores[(n, 6)].samples["fl"][k] for n in ("asphalt_50", "ice_30")])
                for k in (0, 1)
            )
        )[0, 1]
    )
    assert evaluation.scores[("asphalt_50", 6)].wheels["fl"].correlation is None
    context = ReportContext(Path("VehicleDynamics.fmu"), Path("FrictionEstimator.fmu"), 1e-3, {})
    text = render_report(evaluation, paper, context)
    assert "MISSED" in text  # the split run's 0.5 estimate misses both bands and the report says so
