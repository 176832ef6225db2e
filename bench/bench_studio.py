"""The studio's loop with and without a page client, in the same run: the live loop (paper 000's
arm on the hardware plant behind the output stage, paced to the wall clock, 10-tick chunks) is
timed per chunk while its page is served (a) with no client, (b) with the scripted client
connected and reading every frame, and (c) with headless chromium rendering the page (when
chromium is on PATH). The page never holds the loop, so a client may only cost the loop the CPU
it takes from it: the ratios are each phase's chunk time (p50, p99) and its largest lateness
behind the wall clock against phase (a)'s, the phases interleaved over three rounds. The page
shortens Python's switch interval (agonist.app.studio.page.SWITCH_INTERVAL_S) so that its threads
hand the lock to the loop's between two chunks soon. Run: python bench/bench_studio.py
(--smoke: 2 s per phase, one round)"""

import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time

import numpy as np

from agonist.app.studio.page import Page
from agonist.app.studio.remote import StudioClient
from agonist.app.studio.session import Session
from timing import scaled

#: Wall-clock seconds per phase [s], over ROUNDS interleaved rounds.
SECONDS = scaled(30.0, 2.0)
ROUNDS = scaled(3, 1)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def phase(session: Session, seconds: float) -> dict:
    """The chunks' compute times [us], the largest lateness [ms] and the ticks over ``seconds``."""
    session.live.chunk_seconds.clear()
    start = session.live.ticks
    late: list = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        snapshot = session.snapshot()
        late.append(snapshot.lateness)
        time.sleep(0.05)
    return {"chunks": np.array(session.live.chunk_seconds) * 1e6, "late_ms": 1e3 * max(late),
            "ticks": session.live.ticks - start}


def pooled(results: list) -> dict:
    """One phase's rounds together: chunk time p50 and p99 [us], the largest lateness, the ticks."""
    chunks = np.concatenate([result["chunks"] for result in results])
    return {"p50": float(np.percentile(chunks, 50)), "p99": float(np.percentile(chunks, 99)),
            "late_ms": max(result["late_ms"] for result in results),
            "ticks": sum(result["ticks"] for result in results)}


def main():
    session = Session().start()
    page = Page(session, port=free_port())
    time.sleep(1.0)
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    measured: dict = {}
    frames = 0
    for _round in range(ROUNDS):  # interleaved, so that the machine's drift falls on every phase alike
        measured.setdefault("no client", []).append(phase(session, SECONDS / ROUNDS))
        with StudioClient(page.url) as client:
            measured.setdefault("scripted client", []).append(phase(session, SECONDS / ROUNDS))
            frames += client.messages_received()
        if browser is not None:
            profile = tempfile.mkdtemp(prefix="agonist-bench-chromium-")
            chrome = subprocess.Popen([browser, "--headless", "--no-sandbox", "--use-angle=swiftshader",
                                       "--enable-unsafe-swiftshader", f"--user-data-dir={profile}",
                                       "--remote-debugging-port=0", page.url],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
            try:
                time.sleep(3.0)
                measured.setdefault("headless chromium", []).append(phase(session, SECONDS / ROUNDS))
            finally:  # chromium and its renderers, one process group
                os.killpg(chrome.pid, signal.SIGTERM)
                chrome.wait(10)
                shutil.rmtree(profile, ignore_errors=True)
    phases = {name: pooled(results) for name, results in measured.items()}
    page.close()
    session.close()
    print(f"agonist studio benchmark: {SECONDS:g} s per phase in {ROUNDS} rounds, 10-tick chunks at 1 kHz, paced "
          f"(the scripted client read {frames} frames)")
    print(f"{'phase':<20} {'chunk p50 [us]':>15} {'chunk p99 [us]':>15} {'max late [ms]':>14} {'ticks':>7}")
    for name, result in phases.items():
        print(f"{name:<20} {result['p50']:15.1f} {result['p99']:15.1f} {result['late_ms']:14.2f} {result['ticks']:7d}")
    base = phases["no client"]
    ratios = {}
    for name, result in phases.items():
        if name != "no client":
            ratios[f"{name}: chunk p50 / no client"] = round(result["p50"] / base["p50"], 3)
            ratios[f"{name}: chunk p99 / no client"] = round(result["p99"] / base["p99"], 3)
            ratios[f"{name}: ticks / no client"] = round(result["ticks"] / base["ticks"], 3)
    print(json.dumps({"ratios": ratios}))


if __name__ == "__main__":
    main()
