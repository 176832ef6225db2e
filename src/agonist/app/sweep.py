"""The sweep engine: runs a point function at many points, on a local process pool or on Ray, and
gathers one table.

A point is a dict of overrides (for an experiment, dotted fields of its packaged configuration:
``{"case.stiffness": 100.0, "run.duration_s": 6.0}``); the point function takes it and returns
the point's flat metrics (numbers, strings, bools). The engine knows nothing of experiments: an
experiment hands it its point function (:meth:`agonist.app.experiment.Experiment.sweep_point`).
Points are deterministic given their overrides, so a table does not depend on the backend or the
number of workers that produced it. The point function must pickle (a module-level function, or
an object of module-level functions): the pool's workers and Ray's receive it that way.

What is written under ``out_dir``:

- ``points/<point_id>/summary.json``: ``{"experiment"`` (the sweep's name), ``"overrides", "metrics",
  "versions", "git_revision"}``, the summary of each finished point,
  written (atomically: a temporary file, then a rename) as soon as the point ends. An interrupted
  sweep keeps them and a rerun in the same ``out_dir`` skips every point that has one, so
  after changing the experiment's code, sweep into a new ``out_dir``.
- ``results.parquet``: the table :func:`run_sweep` returns, one row per point in the points'
  order: the overrides as columns under their dotted names, then the metrics.

How the local backend runs points: one worker runs them in this process; more start a pool of
persistent processes once per sweep (forked where that is safe, see :func:`local_start_method`,
else spawned), each importing the point function's module once, and feed them chunks of points (one point a
chunk until points are timed, then as many as last about ``CHUNK_TARGET_S``). Every worker, and
this process during a one-worker sweep, runs its BLAS and OpenMP libraries on one thread, so
that a point uses one core whatever the number of workers.
"""

from __future__ import annotations

import ctypes
import itertools
import json
import math
import os
import socket
import sys
import threading
import traceback
import warnings
from collections import deque
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager, nullcontext
from hashlib import sha256
from multiprocessing import get_context
from pathlib import Path
from time import perf_counter
from typing import Callable, Optional, Union

import pandas as pd

from agonist.app.outputs import replacing, write_json
from agonist.app.progress import ProgressBar
from agonist.app.runs import git_revision, versions
from agonist.errors import ConfigError, SweepPointError

BACKENDS = ("local", "ray")
RAY_GCS_PORT = 6379
RAY_CLIENT_PORT = 10001
RAY_CONNECT_TIMEOUT_S = 3.0
HTTP2_PREFACE_AND_EMPTY_SETTINGS = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])
HTTP2_SETTINGS_FRAME = 4
CHUNK_TARGET_S = 0.2           # a chunk of points should last at least this long [s], so that the pool's cost per
                               # task (about a millisecond of pickling and pipe traffic) stays well under 1 %
CHUNKS_IN_FLIGHT_PER_WORKER = 2   # chunks queued or running per worker: the next one is there when one ends
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
THREAD_CONTROLS = (            # what a point may load: (start of the library's file name, thread-count getter, setter)
    (("libopenblas", "libscipy_openblas"), "openblas_get_num_threads", "openblas_set_num_threads"),
    (("libopenblas", "libscipy_openblas"), "openblas_get_num_threads64_", "openblas_set_num_threads64_"),
    (("libopenblas", "libscipy_openblas"), "scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
    (("libmkl_rt",), "MKL_Get_Max_Threads", "MKL_Set_Num_Threads"),
    (("libgomp", "libomp", "libiomp"), "omp_get_max_threads", "omp_set_num_threads"),
)
FORK_AWARE_THREAD_NAMES = ("jemalloc_bg_thd",)   # native threads whose library resets them around a fork


def expand(grid: Union[dict, list], base: Optional[dict] = None) -> list:
    """The points of a sweep, as override dicts.

    ``grid`` is either ``{dotted field: [values]}``, whose Cartesian product is taken in the
    order of the fields as given (the last field varies fastest), or an explicit list of
    override dicts. ``base`` holds overrides applied to every point; a point's own value of a
    field wins over the base's. An empty grid, an empty value list or a value list that is not
    a list is a ConfigError naming it."""
    base = {} if base is None else base
    if not isinstance(base, dict):
        raise ConfigError(f"sweep base must be a dict of dotted overrides, got {base!r}")
    if isinstance(grid, dict):
        if not grid:
            raise ConfigError("sweep grid is empty: give at least one field and its values")
        for field, values in grid.items():
            if not isinstance(values, list):
                raise ConfigError(f"sweep grid field '{field}' must be a list of values, got {values!r}")
            if not values:
                raise ConfigError(f"sweep grid field '{field}' has an empty list of values")
        fields = list(grid)
        points = [dict(zip(fields, values)) for values in itertools.product(*grid.values())]
    elif isinstance(grid, list):
        if not grid:
            raise ConfigError("sweep grid is an empty list of points")
        for index, point in enumerate(grid):
            if not isinstance(point, dict):
                raise ConfigError(f"sweep point {index} must be a dict of dotted overrides, got {point!r}")
        points = [dict(point) for point in grid]
    else:
        raise ConfigError(f"sweep grid must be a dict {{field: [values]}} or a list of override dicts, "
                          f"got {type(grid).__name__}")
    return [{**base, **point} for point in points]


def point_id(overrides: dict) -> str:
    """A stable 12-hex-digit id of a point: the start of the SHA-256 of its overrides as JSON with
    sorted keys. The same overrides always give the same id (``100`` and ``100.0`` differ)."""
    try:
        text = json.dumps(overrides, sort_keys=True, separators=(",", ":"), default=_plain)
    except TypeError as error:
        raise ConfigError(f"sweep point {overrides!r}: values must be numbers, strings, bools or lists "
                          f"of them ({error})") from error
    return sha256(text.encode()).hexdigest()[:12]


def run_sweep(point: Callable[[dict], dict], points: list, out_dir, *, name: Optional[str] = None,
              check: Optional[Callable[[dict, str], None]] = None, workers: int = 1, backend: str = "local",
              address: Optional[str] = None, progress: bool = True) -> pd.DataFrame:
    """Runs ``point(overrides)`` at every point (a list of override dicts, see :func:`expand`) and
    returns the table of results, also written to ``out_dir/results.parquet``.

    ``name`` (default: the point function's) is stored with every point's result and shown on
    the progress bar; ``check(overrides, source)``, when given, raises a ConfigError naming
    ``source`` and the field for a point whose overrides are wrong.

    Everything is checked before any point runs: the point function is callable, the backend is
    ``"local"`` (one worker runs the points in this process; more are a pool of persistent
    processes started for the sweep, see :func:`local_start_method`) or ``"ray"``,
    ``workers >= 1``, every point passes ``check``, and a Ray cluster's ``address`` answers. With
    ``backend="ray"`` and no address, a local Ray
    with ``workers`` CPUs is started for the run and shut down after it; with an address
    (``"host:port"``, ``"ray://host:port"`` or ``"auto"``) the sweep connects, lets the cluster's
    CPUs set the parallelism, and disconnects at the end; if Ray is already initialised in this
    process, that session is used and left as it is.

    Points whose ``summary.json`` exists under ``out_dir/points`` are not run again; how many were
    skipped and run is in the table's ``attrs["skipped"]`` and ``attrs["ran"]`` (and printed when
    ``progress``). A point that fails stops the sweep (the finished points stay written) with
    its overrides in the error."""
    name = name if name is not None else getattr(point, "__qualname__", type(point).__name__)
    _check(point, check, points, workers, backend)
    out_dir = Path(out_dir)
    points_dir = out_dir / "points"
    ids = [point_id(overrides) for overrides in points]
    records = {pid: _read_record(points_dir, pid, name, overrides) for pid, overrides in zip(ids, points)}
    pending = [(pid, overrides) for pid, overrides in zip(ids, points) if records[pid] is None]
    skipped = len(points) - len(pending)

    ray, initialised_here = _connect_ray(address, workers) if backend == "ray" and pending else (None, False)
    if progress and skipped:
        print(f"sweep {name}: skipping {skipped} of {len(points)} points already in {points_dir}",
              file=sys.stderr, flush=True)
    points_dir.mkdir(parents=True, exist_ok=True)
    provenance = {"versions": versions(), "git_revision": git_revision()}
    local_pool = _local_pool(point, workers, len(pending)) if ray is None and pending else nullcontext()
    bar = ProgressBar(desc=f"sweep {name}", unit="run", leave=True) if progress and pending else None
    with local_pool as pool, bar if bar is not None else nullcontext():
        finished = []

        def record(pid: str, overrides: dict, metrics: dict) -> None:
            records[pid] = {"experiment": name, "overrides": _as_json(overrides), "metrics": metrics, **provenance}
            (points_dir / pid).mkdir(exist_ok=True)
            write_json(points_dir / pid / "summary.json", records[pid], indent=1)
            finished.append(pid)
            if bar is not None:
                bar(len(finished), len(pending))

        if bar is not None:  # the bar's monitor thread starts after the pool's processes
            bar(0, len(pending))
        if ray is not None:
            _run_on_ray(ray, point, pending, initialised_here, record)
        elif pool is not None:
            _run_in_pool(pool, point, pending, min(workers, len(pending)), record)
        elif pending:
            _run_in_process(point, pending, record)

    table = pd.DataFrame([{**records[pid]["overrides"], **records[pid]["metrics"]} for pid in ids])
    table.attrs.update(skipped=skipped, ran=len(pending))
    with replacing(out_dir / "results.parquet") as temporary:
        table.to_parquet(temporary, index=False)
    return table


def evaluate(point: Callable[[dict], dict], overrides: dict) -> dict:
    """One point's metrics (what each worker runs). Values are normalised through JSON, so every
    backend returns the same Python types."""
    return _as_json(point(overrides))


def _check(point: Callable, check: Optional[Callable], points: list, workers: int, backend: str) -> None:
    """Every check that needs no cluster; a ConfigError naming the first thing wrong."""
    if backend not in BACKENDS:
        raise ConfigError(f"unknown sweep backend '{backend}'; backends: {', '.join(BACKENDS)}")
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ConfigError(f"sweep workers must be an integer >= 1, got {workers!r}")
    if not callable(point):
        raise ConfigError(f"sweep point function must be callable as point(overrides) -> metrics, got {point!r}")
    if check is not None and not callable(check):
        raise ConfigError(f"sweep check must be callable as check(overrides, source), got {check!r}")
    if not isinstance(points, list) or not points:
        raise ConfigError("sweep has no points: give a non-empty list of override dicts (see sweep.expand)")
    first_index_of = {}
    for index, overrides in enumerate(points):
        if not isinstance(overrides, dict):
            raise ConfigError(f"sweep point {index} must be a dict of dotted overrides, got {overrides!r}")
        if check is not None:
            check(overrides, f"sweep point {index} {overrides}")
        pid = point_id(overrides)
        if pid in first_index_of:
            raise ConfigError(f"sweep point {index} {overrides} repeats point {first_index_of[pid]}")
        first_index_of[pid] = index


def _read_record(points_dir: Path, pid: str, name: str, overrides: dict) -> Optional[dict]:
    """The stored result of a point of the sweep named ``name``, or None if it has none (or an
    unreadable one, rerun)."""
    path = points_dir / pid / "summary.json"
    try:
        stored = json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None
    expected = _as_json(overrides)
    if stored.get("experiment") != name or stored.get("overrides") != expected:
        raise ConfigError(f"{path} holds a result of experiment '{stored.get('experiment')}' at "
                          f"{stored.get('overrides')}, not of '{name}' at {expected}: "
                          f"sweep into another out_dir")
    return stored


def local_start_method() -> str:
    """How a local pool started now would start its workers: ``"fork"`` on Linux when no thread of
    this process could be caught by the fork holding a lock (:func:`_threads_unsafe_to_fork`),
    else ``"spawn"``. A forked worker starts in milliseconds with the point function's modules
    imported; a spawned one is a fresh interpreter that imports them (about 2 s of CPU each). Asking stops
    OpenBLAS's idle worker threads, as a fork would (OpenBLAS starts them again when needed)."""
    if not sys.platform.startswith("linux"):
        return "spawn"
    _stop_openblas_pools()
    return "spawn" if _threads_unsafe_to_fork() else "fork"


def _threads_unsafe_to_fork() -> list:
    """The native ids of this process's threads, besides the calling one, that a fork could catch
    holding a lock: every other Python thread (a progress bar's monitor, Ray's, the caller's) and
    every native thread (an OpenMP or MuJoCo pool) except those named in FORK_AWARE_THREAD_NAMES,
    whose libraries take and reset their locks around a fork (jemalloc, through pthread_atfork)."""
    python_threads = {thread.native_id for thread in threading.enumerate()}
    unsafe = [native_id for native_id in python_threads if native_id != threading.get_native_id()]
    for native_id in _native_thread_ids() - python_threads:
        name = _thread_name(native_id)
        if name is not None and name not in FORK_AWARE_THREAD_NAMES:
            unsafe.append(native_id)
    return unsafe


def _native_thread_ids() -> set:
    """The kernel's ids of every thread of this process (Linux)."""
    return {int(entry) for entry in os.listdir("/proc/self/task")}


def _thread_name(native_id: int) -> Optional[str]:
    """A thread's name as the kernel has it, or None if the thread has ended."""
    try:
        return Path(f"/proc/self/task/{native_id}/comm").read_text().strip()
    except OSError:
        return None


def _stop_openblas_pools() -> None:
    """Stops the worker threads of every OpenBLAS loaded here, as OpenBLAS's own fork handler does
    before each fork anyway (they start again at the next BLAS call that wants them), so that they
    are not threads a fork could catch."""
    for library in _loaded_libraries(("libopenblas", "libscipy_openblas")):
        shutdown = getattr(library, "blas_thread_shutdown_", None)
        if shutdown is not None:
            shutdown()


def _loaded_libraries(name_starts: tuple) -> list:
    """The shared libraries already mapped into this process whose file name starts with one of
    ``name_starts``, opened without loading anything (Linux; elsewhere none)."""
    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        return []
    paths = {fields[5] for fields in (line.split(maxsplit=5) for line in maps.splitlines()) if len(fields) == 6}
    libraries = []
    for path in sorted(paths):
        if Path(path).name.startswith(name_starts) and ".so" in Path(path).name:
            try:
                libraries.append(ctypes.CDLL(path, mode=os.RTLD_NOLOAD))
            except OSError:
                continue
    return libraries


def _thread_controls() -> list:
    """``(getter, setter)`` of the thread count of every BLAS and OpenMP runtime loaded here (see
    THREAD_CONTROLS), each runtime once."""
    controls, seen = [], set()
    for name_starts, getter_name, setter_name in THREAD_CONTROLS:
        for library in _loaded_libraries(name_starts):
            getter, setter = getattr(library, getter_name, None), getattr(library, setter_name, None)
            address = None if setter is None else ctypes.cast(setter, ctypes.c_void_p).value
            if getter is not None and address not in seen:
                seen.add(address)
                controls.append((getter, setter))
    return controls


@contextmanager
def _one_thread_per_library() -> Iterator[None]:
    """Within the block, every BLAS and OpenMP runtime loaded here runs on one thread; after it,
    each has its thread count back (what a one-worker sweep does in the caller's process)."""
    previous = [(setter, getter()) for getter, setter in _thread_controls()]
    for setter, _ in previous:
        setter(1)
    try:
        yield
    finally:
        for setter, count in previous:
            setter(count)


def _start_worker(point: Callable) -> None:
    """Runs once in each pool process before its first point: one thread for every BLAS and
    OpenMP runtime (the environment for those loaded from now on, their own calls for those
    already loaded). ``point`` arrives unpickled, so the modules it needs are imported by now
    (already there in a forked worker)."""
    os.environ.update(SINGLE_THREAD_ENV)
    for _, setter in _thread_controls():
        setter(1)


@contextmanager
def _local_pool(point: Callable, workers: int, points: int) -> Iterator[Optional[ProcessPoolExecutor]]:
    """None for one worker; else a pool of ``min(workers, points)`` persistent processes started
    on entry (before the sweep starts threads of its own, such as the progress bar's monitor).
    On a clean exit the idle workers are shut down; on an error, the points not started are
    cancelled and the running ones left to end without waiting for them."""
    if workers == 1:
        yield None
        return
    pool = ProcessPoolExecutor(max_workers=min(workers, points), mp_context=get_context(local_start_method()),
                               initializer=_start_worker, initargs=(point,))
    with warnings.catch_warnings():
        # Python >= 3.12 warns about any fork of a process with threads; the threads left are fork-aware
        warnings.filterwarnings("ignore", message=r".*use of fork\(\) may lead to deadlocks",
                                category=DeprecationWarning)
        pool.submit(os.getpid)  # the first task starts the processes (every one of them under fork)
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _run_in_process(point: Callable, pending: list, record: Callable) -> None:
    """Runs the points one after another in this process, its BLAS and OpenMP on one thread."""
    with _one_thread_per_library():
        for pid, overrides in pending:
            try:
                metrics = evaluate(point, overrides)
            except Exception as error:
                raise _point_failed(pid, overrides, error) from error
            record(pid, overrides, metrics)


def _run_in_pool(pool: ProcessPoolExecutor, point: Callable, pending: list, workers: int,
                 record: Callable) -> None:
    """Feeds the points to the pool of ``workers`` processes in chunks (see :func:`_chunk_size`), keeping
    CHUNKS_IN_FLIGHT_PER_WORKER chunks queued or running per worker, and records every point of a
    chunk when the chunk returns. A failing point stops the sweep once the points its chunk
    finished before it are recorded."""
    waiting, in_flight = deque(pending), {}
    timed_seconds, timed_points = 0.0, 0
    while waiting or in_flight:
        while waiting and len(in_flight) < CHUNKS_IN_FLIGHT_PER_WORKER * workers:
            seconds_per_point = timed_seconds / timed_points if timed_points else None
            chunk = [waiting.popleft() for _ in range(_chunk_size(seconds_per_point, len(waiting), workers))]
            in_flight[pool.submit(_evaluate_chunk, point, chunk)] = chunk
        finished, _ = wait(in_flight, return_when=FIRST_COMPLETED)
        for future in finished:
            chunk = in_flight.pop(future)
            all_metrics, failure, seconds = _chunk_result(future, chunk)
            for (pid, overrides), metrics in zip(chunk, all_metrics):
                record(pid, overrides, metrics)
            if failure is not None:
                raise failure
            timed_seconds, timed_points = timed_seconds + seconds, timed_points + len(chunk)


def _chunk_size(seconds_per_point: Optional[float], waiting: int, workers: int) -> int:
    """How many of the ``waiting`` points (at least one) to send to a worker as one task: one
    while no point has been timed, then enough to last CHUNK_TARGET_S at ``seconds_per_point``,
    but never more than an equal share of the waiting points among
    CHUNKS_IN_FLIGHT_PER_WORKER chunks per worker, so that the workers finish together."""
    if seconds_per_point is None:
        return 1
    lasting_the_target = math.ceil(CHUNK_TARGET_S / max(seconds_per_point, 1e-9))
    fair_share = waiting // (CHUNKS_IN_FLIGHT_PER_WORKER * workers)
    return max(1, min(lasting_the_target, fair_share))


def _evaluate_chunk(point: Callable, chunk: list) -> tuple:
    """What a worker does with a chunk of ``(point id, overrides)``: ``(metrics of the points
    finished, in order; None or the failure of the point after them as (error, traceback text);
    seconds spent)``. It stops at the first failing point."""
    start, all_metrics = perf_counter(), []
    for pid, overrides in chunk:
        try:
            all_metrics.append(evaluate(point, overrides))
        except Exception as error:
            failure = (_point_failed(pid, overrides, error), traceback.format_exc())
            return all_metrics, failure, perf_counter() - start
    return all_metrics, None, perf_counter() - start


def _chunk_result(future, chunk: list) -> tuple:
    """``(metrics of the points finished, the error to stop the sweep with or None, seconds)`` of
    a chunk's future; a worker that died is a SweepPointError naming the chunk's first point."""
    pid, overrides = chunk[0]
    try:
        all_metrics, failure, seconds = future.result()
    except BrokenProcessPool as error:
        raise SweepPointError(f"sweep point {pid} {overrides}: a worker process died ({error}); spawned workers "
                              f"(see local_start_method) import the caller's main module, so call run_sweep from "
                              f"a script file under if __name__ == '__main__': (not from stdin)", pid,
                              overrides) from error
    except Exception as error:
        raise _point_failed(pid, overrides, error) from error
    if failure is None:
        return all_metrics, None, seconds
    error, worker_traceback = failure
    error.__cause__ = _WorkerTraceback(worker_traceback)
    return all_metrics, error, seconds


class _WorkerTraceback(Exception):
    """The traceback, as text, of an error raised in a worker process (the cause of the error the
    sweep stops with)."""

    def __str__(self) -> str:
        return "\n" + self.args[0]


def _run_on_ray(ray, point: Callable, pending: list, initialised_here: bool, record: Callable) -> None:
    """Runs the points as Ray tasks of one CPU each, recording each as it finishes; then, if this
    sweep initialised Ray, shuts down the local Ray it started or disconnects from the cluster."""
    try:
        task = ray.remote(num_cpus=1)(evaluate)
        running = {task.remote(point, overrides): (pid, overrides) for pid, overrides in pending}
        try:
            while running:
                finished, _ = ray.wait(list(running), num_returns=1)
                pid, overrides = running.pop(finished[0])
                try:
                    metrics = ray.get(finished[0])
                except Exception as error:
                    raise _point_failed(pid, overrides, getattr(error, "cause", None) or error) from error
                record(pid, overrides, metrics)
        finally:
            for reference in running:
                ray.cancel(reference, force=True)
    finally:
        if initialised_here:
            ray.shutdown()


def _connect_ray(address: Optional[str], workers: int) -> tuple:
    """``(ray, initialised_here)``: the ``ray`` module with an existing session as it is, else
    initialised here with a local Ray of ``workers`` CPUs when ``address`` is None, or connected
    to the cluster at ``address`` once it answers (see :func:`_check_reachable`)."""
    try:
        import ray
    except ImportError as error:
        raise ConfigError("the ray backend needs Ray: pip install ray") from error
    if ray.is_initialized():
        return ray, False
    if address is None:
        ray.init(num_cpus=workers, include_dashboard=False, logging_level="WARNING")
        return ray, True
    if address not in ("auto", "local"):
        _check_reachable(address)
    try:
        ray.init(address=address, logging_level="WARNING")
    except Exception as error:
        raise ConfigError(f"ray: cannot connect to the cluster at {address}: {error} "
                          f"({_innermost_message(error)})") from error
    return ray, True


def _innermost_message(error: BaseException) -> str:
    """The last line of the message of the error at the bottom of ``error``'s chain of causes
    (Ray wraps the reason, such as a missing authentication token, several levels deep)."""
    while error.__cause__ is not None or error.__context__ is not None:
        error = error.__cause__ or error.__context__
    lines = [line for line in str(error).splitlines() if line.strip()]
    return lines[-1].strip() if lines else type(error).__name__


def _check_reachable(address: str) -> None:
    """A ConfigError within about 2 RAY_CONNECT_TIMEOUT_S unless ``address`` (``host[:port]`` or
    ``ray://host[:port]``) accepts a TCP connection and answers an HTTP/2 preface with a SETTINGS
    frame, as Ray's gRPC servers do (``ray.init`` itself can wait for minutes on a port that
    accepts but never answers). With ``RAY_USE_TLS`` set, only the TCP connection is checked."""
    client = address.startswith("ray://")
    host_port = address[len("ray://"):] if client else address
    host, _, port_text = host_port.rpartition(":") if ":" in host_port else (host_port, "", "")
    try:
        port = int(port_text) if port_text else (RAY_CLIENT_PORT if client else RAY_GCS_PORT)
    except ValueError as error:
        raise ConfigError(f"ray: address '{address}' must be host:port, ray://host:port or auto") from error
    try:
        with socket.create_connection((host.strip("[]"), port), timeout=RAY_CONNECT_TIMEOUT_S) as connection:
            if os.environ.get("RAY_USE_TLS", "0").lower() in ("1", "true"):
                return
            connection.sendall(HTTP2_PREFACE_AND_EMPTY_SETTINGS)
            reply = b""
            while len(reply) < 9 and (chunk := connection.recv(9 - len(reply))):
                reply += chunk
    except OSError as error:
        raise ConfigError(f"ray: cannot reach the cluster at {host}:{port}: {error}") from error
    if len(reply) < 9 or reply[3] != HTTP2_SETTINGS_FRAME:
        raise ConfigError(f"ray: cannot reach the cluster at {host}:{port}: the port is open but does not "
                          f"answer as a Ray (gRPC) server")


def _point_failed(pid: str, overrides: dict, error: BaseException) -> Exception:
    """The error a failing point stops the sweep with, naming the point: a ConfigError stays one,
    any other error becomes a SweepPointError."""
    message = f"sweep point {pid} {overrides} failed: {type(error).__name__}: {error}"
    return ConfigError(message) if isinstance(error, ConfigError) else SweepPointError(message, pid, overrides)


def _as_json(value):
    """``value`` as it reads back from JSON (tuples as lists, NumPy scalars as Python numbers);
    floats round-trip exactly."""
    return json.loads(json.dumps(value, default=_plain))


def _plain(value):
    """JSON fallback: NumPy scalars as the Python numbers they hold."""
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"{value!r} ({type(value).__name__}) is not JSON serialisable")
