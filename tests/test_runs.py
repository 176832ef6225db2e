"""A run on disk (agonist.app.runs, the app's): a trace read back from Parquet is the trace written,
column for column and type for type, and the summary beside it says what produced it."""

import json

import numpy as np

import agonist as ag
from agonist import sim
from agonist.app.runs import read_trace, write_run, write_trace

Q0 = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])


def pushed_noisy_run():
    """A short run with pushes and noisy sensors: scalar, vector and telemetry columns."""
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    world = sim.World(ag.models.path("kuka_lwr4"))
    controller = ag.Superposition([ag.JointTask(robot, ag.LinearImpedance(np.full(7, 50.0), np.full(7, 5.0)),
                                                target=Q0)], gravity_compensation=True)
    return sim.simulate(world, controller, rate=1000, duration=0.3, initial_q=Q0,
                        pushes=sim.random_pushes("link4", duration=0.3, seed=2, mean_interval=0.1, start=0.0),
                        sensors=sim.SensorModel(position_noise=1e-4, velocity_noise=1e-3, seed=2))


def test_a_trace_read_back_is_the_trace_written(tmp_path):
    trace = pushed_noisy_run()
    assert {values.ndim for values in trace.columns.values()} >= {1, 2}
    write_trace(trace, tmp_path / "trace.parquet")
    loaded = read_trace(tmp_path / "trace.parquet")
    assert loaded.meta == trace.meta and loaded.columns.keys() == trace.columns.keys()
    for name in trace.columns:
        np.testing.assert_array_equal(loaded[name], trace[name], err_msg=name)
        assert loaded[name].dtype == trace[name].dtype, name


def test_write_run_writes_the_trace_and_a_summary_of_what_produced_it(tmp_path):
    trace = pushed_noisy_run()
    summary = write_run(tmp_path / "run", trace, {"experiment": "test"}, {"max_q": float(trace["q"].max())})
    content = json.loads(summary.read_text())
    assert content["config"] == {"experiment": "test"} and content["run"]["ticks_completed"] == len(trace)
    assert content["versions"]["agonist"] == ag.__version__ and content["git_revision"]
    assert {"mujoco", "pinocchio", "numpy", "python"} <= set(content["versions"])
    np.testing.assert_array_equal(read_trace(tmp_path / "run" / "trace.parquet")["q"], trace["q"])
