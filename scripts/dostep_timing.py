"""The controller FMU's fmi2DoStep as a master sees it: FMPy, the Gauss-Seidel loop of
scripts/cosim.py, the 2R plant FMU, the 0.1 m circle; the controller's fmi2DoStep alone, timed
by scripts/baselines.py's CoSimSession (the plant's step and the master's get/set not counted).

Two phases: the excitation (t in 1-8 s: a predictor refresh computed at every sample,
predictor_period 1) and 2 s of control (the law, the rank gate rejecting calm windows). For
`window` 200 (the default) and 1000 (the (n, i, j) = (2, 10, 1000) of docs/results.md), at 1 ms.

Usage: OMP_NUM_THREADS=1 .venv/bin/python scripts/dostep_timing.py
prints median and p99 per window and phase (docs/results.md, "Per-sample cost of the controller").
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baselines import CoSimSession, cost_stats, deepc_reference  # noqa: E402


def main(dt=0.001, windows=(200, 1000), control_time=2.0):
    for window in windows:
        with CoSimSession(dt, {"window": window}) as s:
            ref = deepc_reference("circle", s.t_switch)
            s.excite(ref)
            run = s.track("mfosc", ref, s.t_switch + control_time)
        t, step = run["t"], run["fmu_step"]
        for phase, rows in (("excitation, a refresh every sample", (t >= 1.0) & (t < 8.0)),
                            ("control", t >= s.t_switch - 1e-9)):
            median, p99 = cost_stats(step[rows])
            print(f"window {window}, {phase}: fmi2DoStep median {1e3 * median:.0f} us, "
                  f"p99 {1e3 * p99:.0f} us ({rows.sum()} steps)", flush=True)


if __name__ == "__main__":
    main()
