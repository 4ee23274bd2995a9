"""The default FMUs are built on first use and, in a checkout, rebuilt when a source is newer than
the FMU (roadmu.fmi.builders.ensure_fmu): a stale build/fmus never runs against newer sources."""

from __future__ import annotations

import os
import time

import pytest

from roadmu import paths
from roadmu.fmi import builders


@pytest.fixture
def fake(tmp_path, monkeypatch):
    """A default-FMU folder in tmp_path with one builder that counts its builds."""
    builds = []

    def build(dest, weights_dir=None):
        dest.mkdir(parents=True, exist_ok=True)
        fmu = dest / "Fake.fmu"
        fmu.write_bytes(b"build %d" % len(builds))
        builds.append(fmu)
        return fmu

    monkeypatch.setattr(paths, "FMU_DIR", tmp_path)
    monkeypatch.setattr(paths, "IN_CHECKOUT", True)
    monkeypatch.setitem(builders.BUILDERS, "Fake", build)
    return tmp_path / "Fake.fmu", builds, monkeypatch


def test_a_missing_default_fmu_is_built_once(fake, capsys):
    fmu, builds, monkeypatch = fake
    monkeypatch.setattr(paths, "newest_source_time", lambda: time.time() - 100.0)
    assert builders.ensure_fmu(fmu) == fmu and fmu.read_bytes() == b"build 0"
    builders.ensure_fmu(fmu)
    assert len(builds) == 1
    assert "(first use)" in capsys.readouterr().err


def test_an_fmu_older_than_its_sources_is_rebuilt(fake, capsys):
    fmu, builds, monkeypatch = fake
    fmu.write_bytes(b"stale")
    os.utime(fmu, (time.time() - 100.0, time.time() - 100.0))
    monkeypatch.setattr(paths, "newest_source_time", lambda: time.time() - 50.0)
    builders.ensure_fmu(fmu)
    assert fmu.read_bytes() == b"build 0"
    assert "(its sources changed)" in capsys.readouterr().err
    builders.ensure_fmu(fmu)  # now newer than the sources: kept
    assert len(builds) == 1


def test_an_installed_package_keys_its_fmus_by_the_sources_hash_instead(fake):
    fmu, builds, monkeypatch = fake
    monkeypatch.setattr(paths, "IN_CHECKOUT", False)
    fmu.write_bytes(b"kept")
    os.utime(fmu, (0.0, 0.0))
    builders.ensure_fmu(fmu)
    assert fmu.read_bytes() == b"kept" and not builds


def test_an_fmu_outside_the_default_folder_is_never_touched(fake, tmp_path_factory):
    _, builds, _ = fake
    own = tmp_path_factory.mktemp("own") / "Fake.fmu"
    assert builders.ensure_fmu(own) == own and not own.exists() and not builds


def test_weights_and_sources_count_as_sources_but_bytecode_and_references_do_not():
    files = {path for _, path in paths.fmu_source_files()}
    assert paths.FMU_SOURCES / "estimator" / "weights" / "input_set_7.npz" in files  # retraining rebuilds
    assert paths.VEHICLE_SOURCES / "VehicleDynamics" / "tyre.c" in files
    # importing the code writes bytecode; regress --update writes references: neither is a rebuild
    assert not any("__pycache__" in path.parts or "references" in path.parts for path in files)
