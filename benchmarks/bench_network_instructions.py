"""Instructions per evaluation of the native network (eq. 5 for four wheels), counted by callgrind.

``roadmu bench``'s bare-network row is wall-clock time on a shared machine; the instruction count is
the load-free figure beside it. network.c of the FMU's ``sources/`` is compiled with the FMU's flags
and a small driver that evaluates the FMU's default input set on the bench's features (those of
roadmu/bench/step_timer.c) N and 2N times under ``valgrind --tool=callgrind``; the difference
divided by N is one evaluation without the start-up. Builds: float64 (on x86-64 Linux the AVX2 clone,
which valgrind's CPU reports), float32 (``-DESTIMATOR_FLOAT32``) and the SSE2 baseline
(``-DESTIMATOR_BASELINE_ISA``). Instructions are not time (a division costs more than an add, and
the tanh's chains are latency-bound), but they do not swing with the load.

    python benchmarks/bench_network_instructions.py [--fmu build/fmus/FrictionEstimatorNative.fmu] [-n N]

About 2 s per build.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import tempfile
from pathlib import Path

from roadmu.bench.bare_step import extract_sources
from roadmu.bench.report import default_input_set, network_macs
from roadmu.fmi.c_fmu import CFLAGS

REPO = Path(__file__).resolve().parents[1]
BUILDS = {
    "float64": (),
    "float32": ("-DESTIMATOR_FLOAT32",),
    "float64, SSE2 baseline": ("-DESTIMATOR_BASELINE_ISA",),
}
_DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "network.h"
int main(int argc, char **argv)
{
    /* Four wheels of a braking on snow, as in roadmu/bench/step_timer.c. */
    const double features[N_WHEELS][N_FEATURES] = {{20.0, -6.0, 0.05, 2150.0, 60.0, 300.0},
                                                   {20.0, -6.0, 0.06, 2150.0, 58.0, 280.0},
                                                   {20.0, -6.0, 0.03, 2150.0, 35.0, 150.0},
                                                   {20.0, -6.0, 0.035, 2150.0, 36.0, 160.0}};
    const NetworkWeights *net = argc == 3 ? network_for_input_set(atoi(argv[1])) : NULL;
    long k, count = argc == 3 ? atol(argv[2]) : 0;
    double mu[N_WHEELS];
    volatile double sink = 0.0;
    if (!net) return 1;
    for (k = 0; k < count; k++) {
        network_evaluate(net, features, mu);
        sink += mu[0] + mu[3];
    }
    printf("%.17g\n", sink);
    return 0;
}
"""


def compile_driver(sources: Path, work: Path, flags: tuple[str, ...]) -> Path:
    driver = work / "network_driver.c"
    driver.write_text(_DRIVER)
    executable = work / ("network_driver" + "".join(f.replace("-D", "_") for f in flags))
    cflags = [f for f in CFLAGS if f not in ("-shared", "-fPIC")]
    command = ["gcc", *cflags, *flags, f"-I{sources}", str(driver), str(sources / "network.c")]
    subprocess.run([*command, "-o", str(executable), "-lm"], check=True)
    return executable


def instructions(executable: Path, input_set: int, count: int) -> int:
    command = ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", str(executable)]
    result = subprocess.run([*command, str(input_set), str(count)], capture_output=True, text=True)
    match = re.search(r"Collected : (\d+)", result.stderr)
    if result.returncode != 0 or match is None:
        raise RuntimeError(f"callgrind failed for {executable}:\n{result.stderr[-2000:]}")
    return int(match.group(1))


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--fmu", type=Path, default=REPO / "build" / "fmus" / "FrictionEstimatorNative.fmu")
    parser.add_argument("-n", type=int, default=2000, help="N evaluations (default: %(default)s)")
    args = parser.parse_args()
    input_set, macs = default_input_set(), network_macs()
    print(f"eq. 5 for four wheels, input set {input_set}: {macs} multiply-accumulates")
    print(f"  {'build':<26}{'instructions':>14}{'per MAC':>10}")
    with tempfile.TemporaryDirectory(prefix="roadmu-network-") as tmp:
        work = Path(tmp)
        sources = extract_sources(args.fmu, work)
        for name, flags in BUILDS.items():
            executable = compile_driver(sources, work, flags)
            once, twice = (instructions(executable, input_set, n) for n in (args.n, 2 * args.n))
            per_evaluation = (twice - once) / args.n
            print(f"  {name:<26}{per_evaluation:>14.0f}{per_evaluation / macs:>10.2f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
