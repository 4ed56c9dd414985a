"""Wall time of ``step_responses`` on an FMU: in turn, on a process pool, on a Dask cluster.

The FMU is the delayed-inflow blade of tests/fmu/ (FMI 2.0, compiled here with the system C
compiler and the FMI headers fmpy ships), with ``steps_per_period`` RK4 steps per period so that
a period costs about a millisecond. Each executor gets ``--workers`` worker processes, started
and warmed up (one call) before the timing; each figure is the best of ``--repeats`` calls. The
m·M stepped runs go to the executor, each shipped as the FMU pickled at its saved state (its
settings and its serialized FMU state); the held run is flown in this process. Needs fmpy, a C
compiler and dask.distributed (the test extra). Prints periods, seconds and the speed-up over
the sequential runs; asserts nothing about times (the figures depend on the machine's load).

    python benches/experiments_parallel.py [--steps 4096] [--horizon 30] [--moves 2]
"""

from __future__ import annotations

import argparse
import logging
import math
import multiprocessing
import shutil
import subprocess
import tempfile
import time
import zipfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "tests" / "fmu"
CONTROLS = ["theta0", "theta_s", "theta_c"]
CONSTRAINTS = ["int_beta", "int_2beta_cos", "int_2beta_sin"]


def build_fmu(work: Path) -> Path:
    """tests/fmu/delayed_blade.c compiled into an FMI 2.0 co-simulation FMU in ``work``."""
    import fmpy

    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        raise SystemExit("no C compiler (cc, gcc or clang) on PATH: cannot build the FMU")
    binaries = work / "binaries" / fmpy.platform
    binaries.mkdir(parents=True)
    lib = binaries / ("delayed_blade" + fmpy.sharedLibraryExtension)
    include = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([cc, "-std=c99", "-O2", "-ffp-contract=off", "-shared", "-fPIC",
                    f"-I{include}", str(SRC / "delayed_blade.c"), "-o", str(lib), "-lm"],
                   check=True)
    path = work / "delayed_blade.fmu"
    with zipfile.ZipFile(path, "w") as z:
        z.write(SRC / "modelDescription.xml", "modelDescription.xml")
        z.write(lib, f"binaries/{fmpy.platform}/{lib.name}")
    return path


def best(fn, repeats: int) -> tuple[float, object]:
    """The least wall time of ``fn(r)``, r = 0 … repeats − 1, and the last answer."""
    times, out = [], None
    for r in range(repeats):
        t = time.perf_counter()
        out = fn(r)
        times.append(time.perf_counter() - t)
    return min(times), out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4096, help="RK4 steps per period of the FMU")
    ap.add_argument("--horizon", type=int, default=30)
    ap.add_argument("--moves", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)

    from distributed import Client, LocalCluster
    from rotortrim.experiments import step_responses
    from rotortrim.fmu import FMUSimulator

    with tempfile.TemporaryDirectory() as tmp:
        path = build_fmu(Path(tmp))
        fm = FMUSimulator(path, controls=CONTROLS, constraints=CONSTRAINTS,
                          outputs=["beta", "beta_dot"], period=2 * math.pi,
                          targets=[0.05, 0.0, 0.0],
                          parameters={"k_lambda": 0.8, "steps_per_period": args.steps})
        theta = np.array([0.18, -0.1, 0.02])
        fm.advance(theta)
        token = fm.save()
        t = time.perf_counter()
        for _ in range(20):
            fm.advance(theta)
        period_s = (time.perf_counter() - t) / 20
        fm.restore(token)

        def run(r, executor=None):
            # repeat r holds slightly other controls: Dask keys a task by its arguments, and a
            # repeat of the same ones could be answered from the previous call's results
            return step_responses(fm, theta + 1e-9 * r, horizon=args.horizon, moves=args.moves,
                                  executor=executor)

        rows = []
        t_seq, ref = best(run, args.repeats)
        rows.append(("sequential", t_seq, ref))
        with ProcessPoolExecutor(args.workers,
                                 mp_context=multiprocessing.get_context("spawn")) as pool:
            run(-1, pool)  # start the workers, import rotortrim and fmpy there
            t, out = best(lambda r: run(r, pool), args.repeats)
            rows.append((f"ProcessPoolExecutor({args.workers})", t, out))
        with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                          dashboard_address=":0", silence_logs=logging.ERROR) as cluster, \
                Client(cluster) as client:
            run(-1, client)
            t, out = best(lambda r: run(r, client), args.repeats)
            rows.append((f"dask LocalCluster({args.workers})", t, out))
        fm.close()

    m = len(CONTROLS)
    stepped = m * sum(args.horizon - j for j in range(args.moves))
    print(f"FMU delayed blade, {args.steps} RK4 steps/period: {1e3 * period_s:.3f} ms a period")
    print(f"step_responses: horizon {args.horizon}, moves {args.moves}, {ref.periods} periods "
          f"({args.horizon} held here, {stepped} in {m * args.moves} stepped runs); "
          f"best of {args.repeats}")
    print(f"{'how':<28}{'periods':>8}{'seconds':>10}{'speed-up':>10}{'max |Δ| vs seq':>16}")
    for name, t, out in rows:
        diff = max(float(np.max(np.abs(out.free - ref.free))),
                   float(np.max(np.abs(out.steps - ref.steps))))
        print(f"{name:<28}{out.periods:>8}{t:>10.3f}{t_seq / t:>10.2f}{diff:>16.1e}")


if __name__ == "__main__":
    main()
