"""The core releases the GIL while stepping and stops on Ctrl-C, a run or a campaign."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest
import vlfs
from vlfs import engine

LONG_RUN = """
import signal
import numpy as np, vlfs
# Python keeps SIGINT ignored if it started so (a test runner launched in the
# background by a non-interactive shell): take Ctrl-C as a user's terminal does.
signal.signal(signal.SIGINT, signal.default_int_handler)
n, lags, steps = 30, 1201, 200_000
kernel = np.full((lags, n, n), 1e-3)  # dense: one 30-DOF group
print("started", flush=True)
vlfs.solve_cummins(np.eye(n), np.eye(n), np.zeros((steps, n)), 0.05, kernel=kernel)
print("finished", flush=True)
"""


LONG_CAMPAIGN = """
import signal
import numpy as np
from vlfs import engine
signal.signal(signal.SIGINT, signal.default_int_handler)
n, lags = 30, 1201
model = engine.Model(
    np.eye(n), np.eye(n), 0.05, kernel=np.full((lags, n, n), 1e-3), output_displacement=np.eye(n)
)
seeds = engine.SeedWaves(np.ones((16, 3)), np.ones((16, 3, n), dtype=complex))
print("started", flush=True)
model.run_seeds(seeds, engine.Schedule(10_000_000), threads=2)
print("finished", flush=True)
"""


@pytest.mark.parametrize("script", [LONG_RUN, LONG_CAMPAIGN], ids=["run", "campaign"])
def test_ctrl_c_interrupts_a_long_run(script):
    proc = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(script)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout.readline().strip() == "started"
    time.sleep(1.0)
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert time.perf_counter() - sent < 5.0
    assert "KeyboardInterrupt" in err and "finished" not in out


def test_gil_is_released_while_stepping():
    """A thread ticking every millisecond keeps ticking while the core steps;
    were the GIL held, it could tick only between the ~0.1 s chunks."""
    n, lags, steps = 30, 1201, 20_000
    kernel = np.full((lags, n, n), 1e-3)  # dense: one 30-DOF group
    ticks = 0
    done = threading.Event()

    def run():
        vlfs.solve_cummins(np.eye(n), np.eye(n), np.zeros((steps, n)), 0.05, kernel=kernel)
        done.set()

    worker = threading.Thread(target=run)
    start = time.perf_counter()
    worker.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    duration = time.perf_counter() - start
    worker.join()
    assert duration > 0.2, "the run is too short to tell"
    assert ticks > 0.25 * duration / 0.001


def test_progress_hears_of_every_step_and_can_stop_the_run():
    n, lags, steps = 30, 1201, 20_000
    model = engine.Model(np.eye(n), np.eye(n), 0.05, kernel=np.full((lags, n, n), 1e-3))
    heard = []
    model.simulate(np.zeros((steps, n)), store_states=False, progress=heard.append)
    assert sum(heard) == steps - 1 and len(heard) > 1 and min(heard) > 0

    class Stop(Exception):
        pass

    def stop(_):
        raise Stop

    with pytest.raises(Stop):
        model.simulate(np.zeros((steps, n)), progress=stop)
