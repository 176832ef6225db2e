"""franky-sim as the robot: a MuJoCo FR3 that serves libfranka's network protocol on a loopback
address (``pip install "agonist[franka]"``), started and stopped from Python, in a process group
of its own so that a Ctrl-C reaches the loop first and the ramp-down still has a robot.

It runs the FR3 at 1 kHz paced by the wall clock, clips the commanded torque to the arm's limits
and adds the arm's gravity, as the real arm does. It enforces no torque-rate limit, no reflex and
no timing rule. Its default simulator, Genesis, is not installed, so it is started with
``--simulator mujoco``; it prints "Connect to the server" when it is ready."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Optional

from agonist.arm import models
from agonist.errors import ConfigError

#: What franky-sim prints when it accepts connections.
READY_LINE = "Connect to the server"


def fr3_urdf() -> Path:
    """The FR3 description franky-sim ships (the robot it simulates; the arm ``"fr3"`` of
    :data:`agonist.arm.models.ARMS`)."""
    try:
        return Path(models.resolve("fr3"))
    except ValueError as error:
        raise ConfigError(str(error)) from None


class FrankySim:
    """franky-sim on ``address`` (default: a random 127.x.y.z of its own, so that several can run),
    as a context manager: ``with FrankySim() as robot: FrankaLoop(controller, robot.address, "ignore")``.

    Args:
        address: the loopback address to serve on.
        start_timeout_s: how long it may take to say it is ready [s].
    """

    def __init__(self, address: Optional[str] = None, start_timeout_s: float = 60.0):
        fr3_urdf()  # franky-sim is installed
        self.address = address or f"127.{random.randint(1, 250)}.{random.randint(1, 250)}.{random.randint(2, 250)}"
        self.start_timeout_s = float(start_timeout_s)
        self.process: Optional[subprocess.Popen] = None

    def start(self) -> FrankySim:
        """Starts the server and waits until it is ready; a server that exits or stays silent
        raises a RuntimeError with what it printed."""
        self.process = subprocess.Popen([sys.executable, "-m", "franky_sim.run_server", "--hostname", self.address,
                                         "--simulator", "mujoco"], stdout=subprocess.PIPE,
                                        stderr=subprocess.STDOUT, text=True, start_new_session=True)
        assert self.process.stdout is not None
        deadline, printed = time.monotonic() + self.start_timeout_s, []
        while time.monotonic() < deadline:
            line = self.process.stdout.readline()
            printed.append(line)
            if READY_LINE in line:
                return self
            if not line and self.process.poll() is not None:
                break
        self.stop()
        raise RuntimeError(f"franky-sim did not start on {self.address}: {''.join(printed)[-2000:]}")

    def stop(self) -> None:
        """Stops the server (its whole process group), if it runs."""
        if self.process is None or self.process.poll() is not None:
            return
        os.killpg(self.process.pid, signal.SIGTERM)
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait()

    def __enter__(self) -> FrankySim:
        return self.start()

    def __exit__(self, *_exception) -> None:
        self.stop()
