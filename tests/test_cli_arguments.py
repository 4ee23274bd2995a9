"""Every numeric option of the command line is checked by argparse: a bad value exits with status 2
and a usage line naming the option, before any work starts; ``roadmu --version`` prints the version."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version

import pytest

from roadmu.cli import build_parser

BAD = [
    ("simulate", "snow_45", "--step", "0"),
    ("simulate", "snow_45", "--step", "-1e-3"),
    ("simulate", "snow_45", "--step", "nan"),
    ("simulate", "snow_45", "--decimation", "0"),
    ("simulate", "snow_45", "--decimation", "1.5"),
    ("bench", "--steps", "0"),
    ("bench", "--step", "inf"),
    ("evaluate", "--jobs", "0"),
    ("regress", "--jobs", "-2"),
    ("dataset", "--jobs", "two"),
    ("train", "--epochs", "0"),
    ("sweep", "any.toml", "--jobs", "0"),
    ("replay", "x.csv", "--input-set", "8"),
    ("ssp", "snow_45", "--out", "x.ssp", "--step", "0"),
]


@pytest.mark.parametrize("argv", BAD, ids=[" ".join(a) for a in BAD])
def test_bad_numbers_exit_2_naming_the_option(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        build_parser().parse_args(list(argv))
    assert exit_info.value.code == 2
    option = [a for a in argv if a.startswith("--")][-1]
    assert f"argument {option}" in capsys.readouterr().err


def test_good_numbers_parse():
    args = build_parser().parse_args(["simulate", "snow_45", "--step", "2e-3", "--decimation", "5"])
    assert (args.step, args.decimation) == (2e-3, 5)


def test_version_and_a_cli_misuse_without_traceback():
    result = subprocess.run([sys.executable, "-m", "roadmu.cli", "--version"], capture_output=True, text=True)
    assert result.stdout.strip() == f"roadmu {version('roadmu')}"
    result = subprocess.run(
        [sys.executable, "-m", "roadmu.cli", "simulate", "snow_45", "--step", "0"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "argument --step: must be a finite number > 0, got 0" in result.stderr
