"""The controller FMU's fmi2DoStep as a master sees it: FMPy, the Gauss-Seidel loop of
scripts/cosim.py, the 2R plant FMU, the default circle at 1 ms; `time.perf_counter` around the
controller's fmi2DoStep alone (the plant's step and the master's get/set not counted).

Two phases of one run: the excitation (t in 1-8 s: a predictor refresh computed at every sample,
predictor_period 1) and control (t >= 11 s: the law, the rank gate rejecting calm windows). For
`window` 200 (the default) and 1000 (the (n, i, j) = (2, 10, 1000) of docs/results.md).

Usage: OMP_NUM_THREADS=1 .venv/bin/python scripts/dostep_timing.py
prints median and p99 per window and phase (docs/results.md, "Per-sample cost of the controller").
"""
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import cosim  # noqa: E402


class TimedPair(cosim._Pair):
    """cosim's pair, with the controller's doStep timed: (t, seconds) in `times`."""

    times = []

    def do_steps(self, t, h):
        start = time.perf_counter()
        status = self.controller.fmu.fmi2DoStep(self.controller.fmu.component, t, h, 1)
        TimedPair.times.append((t, time.perf_counter() - start))
        try:
            self.plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except cosim.FMICallException:
            return status, True
        return status, False


def main(dt=0.001, windows=(200, 1000)):
    cosim._Pair = TimedPair   # cosimulate builds its pair from the module's name
    for window in windows:
        TimedPair.times = []
        cosim.cosimulate(13.0, dt, controller_params={"sample_time": dt, "window": window})
        a = np.array(TimedPair.times)
        for phase, rows in (("excitation, a refresh every sample", (a[:, 0] >= 1.0) & (a[:, 0] < 8.0)),
                            ("control", a[:, 0] >= 11.0)):
            us = a[rows, 1] * 1e6
            print(f"window {window}, {phase}: fmi2DoStep median {np.median(us):.0f} us, "
                  f"p99 {np.percentile(us, 99):.0f} us ({rows.sum()} steps)", flush=True)


if __name__ == "__main__":
    main()
