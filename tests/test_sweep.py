"""roadmu sweep on the local executor: the smoke spec's table scored like evaluate, content keys,
resuming after an interrupt, and spec errors as one-line messages with exit code 2."""

from __future__ import annotations

import json

import pytest
from sweep_support import smoke_spec

from roadmu.cli import main
from roadmu.cosim.batch import RunSetup, run_scenarios
from roadmu.evaluation.catalogue import run_trace
from roadmu.evaluation.scoring import score_run
from roadmu.sweep import runner
from roadmu.sweep.spec import SpecError, load_sweep


@pytest.fixture(scope="module")
def spec(tmp_path_factory, fmu_dir):
    return smoke_spec(tmp_path_factory.mktemp("spec"), fmu_dir)


@pytest.fixture(scope="module")
def clean(spec, tmp_path_factory):
    """The smoke sweep run once, from nothing, on two local processes."""
    out = tmp_path_factory.mktemp("clean")
    result = runner.run_sweep(load_sweep(spec), out, "local", jobs=2, progress=False)
    return out, result


def _row(rows, value, estimator):
    (row,) = [r for r in rows if r["value"] == value and r["estimator"] == estimator]
    return row


def test_smoke_sweep_scores_like_evaluate(clean, fmu_dir):
    _, result = clean
    assert (result.ran, result.cached, len(result.rows)) == (4, 0, 4)
    setup = RunSetup(fmu_dir / "VehicleDynamics.fmu", fmu_dir / "FrictionEstimator.fmu", (6,))
    record = run_scenarios(setup, ["asphalt_50"], jobs=1, progress=False)["asphalt_50"]
    evaluated = score_run(run_trace(record, 6))
    baseline = _row(result.rows, 0.0, "python")
    assert baseline["samples"] == evaluated.overall.samples
    assert baseline["outliers_pct"] == pytest.approx(100 * evaluated.overall.outlier_share, abs=1e-12)
    assert baseline["mae"] == pytest.approx(evaluated.overall.mae, abs=1e-12)
    assert baseline["time_to_band_s"] == evaluated.worst_time_to_band
    # Python and native estimators agree to the parity bound under the perturbation too.
    for value in (0.0, 0.2):
        python, native = _row(result.rows, value, "python"), _row(result.rows, value, "native")
        assert python["outliers_pct"] == native["outliers_pct"]
        assert python["mae"] == pytest.approx(native["mae"], abs=1e-6)
    # A mass estimate 20 % high reads as a firmer road on asphalt: more outliers.
    assert _row(result.rows, 0.2, "python")["outliers_pct"] > baseline["outliers_pct"] + 5


def test_outputs_are_a_table_plots_and_a_summary(clean, spec):
    from roadmu.sweep.report import write_outputs

    out, result = clean
    written = write_outputs(load_sweep(spec), result.rows, out, "roadmu sweep smoke.toml", "test")
    names = {p.name for p in written}
    assert {"cases.csv", "summary.md", "axis0_perturbation_mass_error.png"} <= names
    lines = (out / "cases.csv").read_text().splitlines()
    assert len(lines) == 5 and lines[0].startswith("axis,value,scenario,kind,estimator,samples,outliers_pct")
    if "cases.parquet" in names:
        import pyarrow.parquet as pq

        assert pq.read_table(out / "cases.parquet").num_rows == 4
    assert "| 0.2 |" in (out / "summary.md").read_text()


def test_interrupted_sweep_reruns_only_the_missing_cases(clean, spec, tmp_path, monkeypatch):
    stored = []
    original = runner._store

    def store_then_interrupt(out, key, case, metrics):
        original(out, key, case, metrics)
        stored.append(key)
        if len(stored) == 2:
            raise KeyboardInterrupt  # Ctrl-C right after the second case was saved

    monkeypatch.setattr(runner, "_store", store_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        runner.run_sweep(load_sweep(spec), tmp_path, "local", jobs=2, progress=False)
    monkeypatch.setattr(runner, "_store", original)
    assert len(list((tmp_path / "cases").glob("*.json"))) == 2
    resumed = runner.run_sweep(load_sweep(spec), tmp_path, "local", jobs=2, progress=False)
    assert (resumed.ran, resumed.cached) == (2, 2)
    assert resumed.rows == clean[1].rows
    again = runner.run_sweep(load_sweep(spec), tmp_path, "local", jobs=2, progress=False)
    assert (again.ran, again.cached) == (0, 4)


def test_a_damaged_case_file_is_run_again(clean, spec, tmp_path):
    out, result = clean
    (tmp_path / "cases").mkdir()
    for path in (out / "cases").glob("*.json"):
        (tmp_path / "cases" / path.name).write_text(path.read_text())
    victim = sorted((tmp_path / "cases").glob("*.json"))[0]
    victim.write_text(victim.read_text()[:50])  # a partial write
    resumed = runner.run_sweep(load_sweep(spec), tmp_path, "local", jobs=1, progress=False)
    assert (resumed.ran, resumed.cached) == (1, 3)
    assert resumed.rows == result.rows
    assert json.loads(victim.read_text())["key"] == victim.stem


def test_keys_follow_content_and_shared_baselines_run_once(spec, tmp_path):
    sweep = load_sweep(spec)
    assert len(set(sweep.cases)) == 4
    text = spec.read_text() + '\n[[axis]]\ntarget = "perturbation.pressure_offset"\nvalues = [0.0, 2.0]\n'
    two_axes = tmp_path / "two.toml"
    two_axes.write_text(text)
    sweep2 = load_sweep(two_axes)
    # pressure_offset 0 is mass_error 0: same content, same key, one simulation for two rows.
    assert len(sweep2.rows) == 8 and len(sweep2.cases) == 6
    assert set(sweep.cases) <= set(sweep2.cases)
    seeded = tmp_path / "seeded.toml"
    seeded.write_text(spec.read_text().replace("seed = 1", "seed = 2"))
    assert not set(load_sweep(seeded).cases) & set(sweep.cases)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ('target = "perturbation.mass_error"', 'target = "perturbation.mass"'),
            "unknown target 'perturbation.mass'",
        ),
        (("input_set = 6 }", "input_sets = 6 }"), "has no parameter 'input_sets'"),
        (("values = [0.0, 0.2]", "values = []"), "values must be a non-empty list"),
        (('catalogue = ["asphalt_50"]', 'catalogue = ["asphalt_51"]'), "unknown scenario 'asphalt_51'"),
        (
            ('target = "perturbation.mass_error"', 'target = "perturbation.noise_scale"'),
            "noise_scale must be >= 1",
        ),
    ],
)
def test_spec_errors_name_the_field(spec, tmp_path, capsys, edit, message):
    bad = tmp_path / "bad.toml"
    bad.write_text(spec.read_text().replace(*edit))
    with pytest.raises(SpecError, match=message):
        load_sweep(bad)
    assert main(["sweep", str(bad), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert error.startswith("roadmu sweep: error: bad.toml: ") and len(error.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_cli_misuse_exits_2(spec, tmp_path, capsys):
    assert main(["sweep", str(spec), "--address", "auto"]) == 2
    assert "--address needs --executor ray" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", str(spec), "--executor", "dask"])
    assert exit_info.value.code == 2


def test_foreign_and_grid_runs_join_the_catalogue_and_get_their_calibration(spec, tmp_path):
    from roadmu.scenarios.calibration import calibration_of
    from roadmu.scenarios.foreign import foreign_suite

    suite = foreign_suite().select("dev")
    name = next(iter(suite.scenarios))
    text = spec.read_text().replace(
        'catalogue = ["asphalt_50"]', f'catalogue = []\nforeign = ["{name}"]\ngrid_held_out = 1'
    )
    mixed = tmp_path / "mixed.toml"
    mixed.write_text(text)
    sweep = load_sweep(mixed)
    assert name in [s.name for s in sweep.scenarios] and len(sweep.scenarios) == 2
    case = next(c for c in sweep.cases.values() if c.scenario.name == name)
    expected = calibration_of(suite.scenarios[name].parameters)
    assert {k: case.estimator_parameters[k] for k in expected} == expected
    assert expected != calibration_of({})  # a foreign car: another data sheet than the paper's
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(f'foreign = ["{name}"]', 'foreign = ["no_such_car"]'))
    with pytest.raises(SpecError, match="unknown run"):
        load_sweep(bad)
