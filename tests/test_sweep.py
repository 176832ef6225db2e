"""The sweep engine on real runs of "rotary-case" through its point function (6 s of simulated
time, ~0.4 s a point): the backends agree exactly, an interrupted sweep resumes, and bad specs
fail before anything runs; on short runs (5.5 s at 50 Hz, ~30 ms a point, which the local pool
sends in chunks): the pool's workers, forked or spawned, give the numbers this process gives; and
on a point function that is no experiment at all."""

import json
import socket
import subprocess
import sys
import threading
import time

import pandas as pd
import pytest

from agonist import ConfigError
from agonist.app import registry, sweep
from agonist.app.sweep import expand, point_id, run_sweep
from extras import needed, unavailable

EXPERIMENT = "rotary-case"
POINT = registry.sweep_point(EXPERIMENT)
BASE = {"run.duration_s": 6.0}
GRID = {"case.rule": ["original", "antagonist"], "case.stiffness": [10.0, 100.0]}
METRICS = ["nmse", "nmse_last5s", "final_torque_error_nm", "max_force_jump_at_switch", "switches", "case"]
SHORT_BASE = {"run.duration_s": 5.5, "case.control_period_s": 0.02, "run.physics_steps": 1}
SHORT_GRID = {"case.rule": ["original", "antagonist"], "case.stiffness": [10.0 + 5.0 * k for k in range(12)]}


@pytest.fixture(scope="module")
def points():
    return expand(GRID, base=BASE)


@pytest.fixture(scope="module")
def reference(points, tmp_path_factory):
    """The grid run in this process, one point after another."""
    return POINT.sweep(points, tmp_path_factory.mktemp("reference"), progress=False)


@pytest.fixture(scope="module")
def short_points():
    return expand(SHORT_GRID, base=SHORT_BASE)


@pytest.fixture(scope="module")
def short_reference(short_points, tmp_path_factory):
    """The short grid run in this process."""
    return POINT.sweep(short_points, tmp_path_factory.mktemp("short"), progress=False)


@pytest.fixture
def python_thread():
    """A Python thread that runs until the test ends (so a pool cannot fork safely)."""
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait, daemon=True)
    thread.start()
    yield thread
    stop.set()
    thread.join()


def test_expand_is_the_product_in_order_with_the_base_under_each_point():
    assert expand({"a": [1, 2], "b": ["x", "y"]}, base={"c": 0, "a": 9}) == [
        {"c": 0, "a": 1, "b": "x"}, {"c": 0, "a": 1, "b": "y"}, {"c": 0, "a": 2, "b": "x"}, {"c": 0, "a": 2, "b": "y"}]
    assert expand([{"a": 1}, {"b": 2}], base={"c": 3}) == [{"c": 3, "a": 1}, {"c": 3, "b": 2}]


def test_point_id_is_stable_and_ignores_key_order():
    assert point_id({"a": 1.0, "b": "x"}) == point_id({"b": "x", "a": 1.0})
    assert point_id({"a": 1.0}) != point_id({"a": 2.0})
    assert len(point_id({"a": 1.0})) == 12


def test_table_has_one_row_per_point_in_order(reference):
    assert list(reference.columns[:3]) == ["run.duration_s", "case.rule", "case.stiffness"]
    assert reference[["case.rule", "case.stiffness"]].values.tolist() == [
        ["original", 10.0], ["original", 100.0], ["antagonist", 10.0], ["antagonist", 100.0]]
    assert reference["stiffness"].tolist() == reference["case.stiffness"].tolist()
    assert reference.attrs == {"skipped": 0, "ran": 4}


def test_backends_and_worker_counts_give_identical_numbers(points, reference, tmp_path):
    ray = needed("ray")
    two_workers = POINT.sweep(points, tmp_path / "local2", workers=2, progress=False)
    on_ray = POINT.sweep(points, tmp_path / "ray", workers=2, backend="ray", progress=False)
    assert not ray.is_initialized(), "the sweep shuts down the local Ray it started"
    for table in (two_workers, on_ray):
        pd.testing.assert_frame_equal(table, reference, check_exact=True)
        assert table[METRICS].equals(reference[METRICS])
    assert pd.read_parquet(tmp_path / "ray" / "results.parquet").equals(reference)


def test_interrupted_sweep_keeps_its_points_and_a_rerun_runs_only_the_missing(points, reference, tmp_path):
    crashing = points[:2] + [{**BASE, "run.duration_s": 4.0}] + points[2:]
    with pytest.raises(ConfigError, match="run.duration_s must exceed"):
        POINT.sweep(crashing, tmp_path, progress=False)
    files = sorted((tmp_path / "points").glob("*/summary.json"))
    assert [file.parent.name for file in files] == sorted(point_id(overrides) for overrides in points[:2])
    first_written = {file.parent.name: file.stat().st_mtime_ns for file in files}

    time.sleep(0.01)
    resumed = POINT.sweep(points, tmp_path, progress=False)
    assert resumed.attrs == {"skipped": 2, "ran": 2}
    assert {pid: (tmp_path / "points" / pid / "summary.json").stat().st_mtime_ns
            for pid in first_written} == first_written
    pd.testing.assert_frame_equal(resumed, reference, check_exact=True)

    (tmp_path / "points" / point_id(points[3]) / "summary.json").unlink()
    again = POINT.sweep(points[::-1], tmp_path, progress=False)
    assert again.attrs == {"skipped": 3, "ran": 1}
    pd.testing.assert_frame_equal(again.iloc[::-1].reset_index(drop=True), reference, check_exact=True)
    stored = json.loads((tmp_path / "points" / point_id(points[3]) / "summary.json").read_text())
    assert stored["overrides"] == points[3] and stored["metrics"]["nmse"] == reference["nmse"][3]


def test_short_points_in_chunks_on_persistent_workers_give_the_in_process_numbers(short_points, short_reference,
                                                                                 tmp_path):
    pooled = POINT.sweep(short_points, tmp_path, workers=2, progress=False)
    pd.testing.assert_frame_equal(pooled, short_reference, check_exact=True)
    assert pooled.attrs == {"skipped": 0, "ran": len(short_points)}


def test_spawned_workers_give_the_in_process_numbers(short_points, short_reference, python_thread, tmp_path):
    assert sweep.local_start_method() == "spawn"
    spawned = POINT.sweep(short_points, tmp_path, workers=2, progress=False)
    pd.testing.assert_frame_equal(spawned, short_reference, check_exact=True)


def test_a_point_failing_in_the_pool_keeps_the_points_finished(short_points, short_reference, tmp_path):
    """Whichever points finished before the failure was seen stay written, each with the numbers
    this process gives, and a rerun runs only the others."""
    middle = len(short_points) // 2
    crashing = short_points[:middle] + [{**SHORT_BASE, "run.duration_s": 4.0}] + short_points[middle:]
    with pytest.raises(ConfigError, match="run.duration_s must exceed") as error:
        POINT.sweep(crashing, tmp_path, workers=2, progress=False)
    assert "paper001" in str(error.value.__cause__), "the worker's traceback is the cause"
    nmse_of = dict(zip((point_id(overrides) for overrides in short_points), short_reference["nmse"]))
    stored = {file.parent.name: json.loads(file.read_text()) for file in (tmp_path / "points").glob("*/summary.json")}
    assert set(stored) <= set(nmse_of)
    assert all(summary["metrics"]["nmse"] == nmse_of[pid] for pid, summary in stored.items())

    resumed = POINT.sweep(short_points, tmp_path, workers=2, progress=False)
    assert resumed.attrs == {"skipped": len(stored), "ran": len(short_points) - len(stored)}
    pd.testing.assert_frame_equal(resumed, short_reference, check_exact=True)


def test_chunks_are_single_points_until_timed_then_last_the_target_within_a_fair_share():
    workers, share = 2, sweep.CHUNKS_IN_FLIGHT_PER_WORKER * 2
    assert sweep._chunk_size(None, 100, workers) == 1
    assert sweep._chunk_size(sweep.CHUNK_TARGET_S, 100, workers) == 1
    assert sweep._chunk_size(10 * sweep.CHUNK_TARGET_S, 100, workers) == 1
    small = sweep._chunk_size(sweep.CHUNK_TARGET_S / 10, 1000, workers)
    assert small * sweep.CHUNK_TARGET_S / 10 >= sweep.CHUNK_TARGET_S and small > 1
    assert sweep._chunk_size(1e-6, 100, workers) == 100 // share
    assert all(sweep._chunk_size(1e-6, waiting, workers) == max(1, waiting // share) for waiting in range(1, 20))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork is used on Linux only")
def test_forked_workers_give_the_in_process_numbers(tmp_path):
    """In a fresh process (this one may hold threads Ray left), after a sweep in the process has
    loaded everything a point needs: numpy's OpenBLAS and pyarrow's jemalloc, which start
    threads, MuJoCo, Pinocchio and OpenMP. None of that keeps the pool from forking."""
    script = ("import sys\n"
              "from agonist.app import registry\n"
              "from agonist.app.sweep import expand, local_start_method\n"
              f"point = registry.sweep_point({EXPERIMENT!r})\n"
              f"points = expand({SHORT_GRID!r}, base={SHORT_BASE!r})\n"
              "in_process = point.sweep(points, sys.argv[1] + '/1', progress=False)\n"
              "print(local_start_method())\n"
              "forked = point.sweep(points, sys.argv[1] + '/2', workers=2, progress=False)\n"
              "print(forked.equals(in_process) and forked.dtypes.equals(in_process.dtypes))")
    answer = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True,
                            check=True)
    assert answer.stdout.split() == ["fork", "True"]


def test_a_python_thread_keeps_the_pool_from_forking(python_thread):
    assert sweep.local_start_method() == "spawn"


def test_a_worker_runs_blas_and_openmp_on_one_thread():
    if not sweep._thread_controls():
        unavailable("no BLAS or OpenMP runtime with a thread-count call is loaded")
    script = ("import json, os\n"
              "from agonist.app import sweep\n"
              "from agonist.app import registry\n"
              f"sweep._start_worker(registry.sweep_point({EXPERIMENT!r}))\n"
              "print(json.dumps({'counts': [getter() for getter, _ in sweep._thread_controls()],\n"
              "                  'env': {name: os.environ[name] for name in sweep.SINGLE_THREAD_ENV}}))")
    worker = json.loads(subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                                       check=True).stdout)
    assert worker["counts"] and set(worker["counts"]) == {1}
    assert worker["env"] == sweep.SINGLE_THREAD_ENV


def test_a_one_worker_sweep_runs_the_libraries_on_one_thread_and_gives_their_counts_back(short_points, tmp_path):
    before = [getter() for getter, _ in sweep._thread_controls()]
    if not before:
        unavailable("no BLAS or OpenMP runtime with a thread-count call is loaded")
    with sweep._one_thread_per_library():
        assert {getter() for getter, _ in sweep._thread_controls()} == {1}
    POINT.sweep(short_points[:2], tmp_path, progress=False)
    assert [getter() for getter, _ in sweep._thread_controls()] == before


def test_unknown_parameter_is_named_with_its_point_before_anything_runs(points, tmp_path):
    bad = {**BASE, "case.stifness": 10.0}
    with pytest.raises(ConfigError, match=r"unknown field 'case\.stifness'") as error:
        POINT.sweep(points + [bad], tmp_path, progress=False)
    assert "sweep point 4" in str(error.value) and "'case.stifness': 10.0" in str(error.value)
    assert not (tmp_path / "points").exists()


@pytest.mark.parametrize("grid, message", [
    ({}, "grid is empty"),
    ([], "empty list of points"),
    ({"case.stiffness": []}, "'case.stiffness' has an empty list"),
    ({"case.stiffness": 10.0}, "'case.stiffness' must be a list"),
])
def test_bad_grid_is_refused(grid, message):
    with pytest.raises(ConfigError, match=message):
        expand(grid)


@pytest.mark.parametrize("point, options, message", [
    (POINT, {"backend": "dask"}, "unknown sweep backend 'dask'; backends: local, ray"),
    (POINT, {"workers": 0}, "workers must be an integer >= 1"),
    ("rotary-case", {}, "point function must be callable"),
    (POINT, {"check": "strict"}, "check must be callable"),
])
def test_bad_sweep_spec_fails_before_running(point, options, message, points, tmp_path):
    with pytest.raises(ConfigError, match=message):
        run_sweep(point, points, tmp_path, progress=False, **options)
    assert not (tmp_path / "points").exists()


@pytest.mark.parametrize("experiment, message", [
    ("figure8", "experiment 'figure8' is not sweepable"),
    ("no-such-experiment", "unknown experiment 'no-such-experiment'"),
])
def test_only_a_sweepable_experiment_has_a_point_function(experiment, message):
    with pytest.raises(ConfigError, match=message) as error:
        registry.sweep_point(experiment)
    assert "rotary-case" in str(error.value), "the error lists what there is"


def arithmetic(overrides: dict) -> dict:
    """A point function that is no experiment: the sum and product of the point's a and b."""
    return {"sum": overrides["a"] + overrides["b"], "product": overrides["a"] * overrides["b"]}


def positive_a(overrides: dict, source: str) -> None:
    if overrides["a"] <= 0:
        raise ConfigError(f"{source}: a must be > 0, got {overrides['a']}")


def test_the_engine_runs_any_point_function_in_process_and_in_a_pool(tmp_path):
    points = expand({"a": [1, 2, 3], "b": [0.5, 4.0]})
    in_process = run_sweep(arithmetic, points, tmp_path / "1", name="arithmetic", progress=False)
    pooled = run_sweep(arithmetic, points, tmp_path / "2", name="arithmetic", workers=2, progress=False)
    pd.testing.assert_frame_equal(pooled, in_process, check_exact=True)
    assert in_process["sum"].tolist() == [p["a"] + p["b"] for p in points]
    assert in_process["product"].tolist() == [p["a"] * p["b"] for p in points]
    stored = json.loads((tmp_path / "1" / "points" / point_id(points[0]) / "summary.json").read_text())
    assert stored["experiment"] == "arithmetic" and stored["metrics"] == arithmetic(points[0])


def test_a_check_refuses_a_point_before_anything_runs(tmp_path):
    points = expand({"a": [1, -2], "b": [1.0]})
    with pytest.raises(ConfigError, match=r"sweep point 1 \{'a': -2, 'b': 1.0\}: a must be > 0, got -2"):
        run_sweep(arithmetic, points, tmp_path, check=positive_a, progress=False)
    assert not (tmp_path / "points").exists()


@pytest.mark.parametrize("answering", ["closed port", "silent server"])
def test_unreachable_ray_address_fails_before_ray_starts(answering, points, tmp_path):
    """A closed port, and a port that accepts connections but never answers (on which ray.init
    itself would wait for minutes), both fail at the sweep's own probe, before ray.init and
    before anything runs."""
    ray = needed("ray")
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{listener.getsockname()[1]}"
        if answering == "silent server":
            listener.listen(1)
        else:
            listener.close()
        with pytest.raises(ConfigError, match=f"ray: cannot reach the cluster at {address}"):
            POINT.sweep(points, tmp_path, backend="ray", address=address, progress=False)
    assert not ray.is_initialized(), "the probe refused the address, not ray.init"
    assert not (tmp_path / "points").exists()
