"""Robustness figures (hybridc/simulate/robustness.py): the bisection on predicates whose threshold is known, and
RABBIT's disturbances in MuJoCo (a tiny push survives, a huge one falls, the terrace is where the feet land)."""
from __future__ import annotations

import os

import numpy as np
import pytest

from hybridc.simulate.robustness import bisect, describe_figure

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_bisection_brackets_a_known_threshold_exactly():
    """Survives up to 0.37 on [0, 1]: both ends, then 5 halvings, 0.5 F, 0.25 P, 0.375 F, 0.3125 P, 0.34375 P."""
    calls = []

    def survives(x):
        calls.append(x)
        return x <= 0.37

    t = bisect(survives, 0.0, 1.0, max_evaluations=7)
    assert t.bracket == (0.34375, 0.375) and t.value == 0.34375 and t.status == "bracketed"
    assert calls == [0.0, 1.0, 0.5, 0.25, 0.375, 0.3125, 0.34375]
    assert t.trials == [(x, x <= 0.37) for x in calls]


def test_bisection_downwards_and_by_tolerance():
    """The smallest μ survived: from 0.5 (survives) down to 0 (falls), threshold 0.2, stopped at a width of 0.05:
    0.25 P, 0.125 F, 0.1875 F, 0.21875 P."""
    t = bisect(lambda m: m >= 0.2, 0.5, 0.0, tolerance=0.05, max_evaluations=100)
    assert t.bracket == (0.21875, 0.1875) and t.value == 0.21875
    assert len(t.trials) == 2 + 4 and abs(t.bracket[0] - t.bracket[1]) <= 0.05


def test_bisection_ends():
    """The whole bracket survived: the value is its failing end, a lower bound; the passing end fell: no value."""
    whole = bisect(lambda x: True, 0.0, 10.0, max_evaluations=5)
    assert whole.bracket == (10.0, None) and whole.value == 10.0 and len(whole.trials) == 2
    assert whole.status == "survives the whole bracket"
    none = bisect(lambda x: False, 0.0, 10.0, max_evaluations=5)
    assert none.bracket == (None, 0.0) and none.value is None and len(none.trials) == 1
    assert "falls already" in describe_figure({"label": "push", "unit": "N s", "bracket": list(none.bracket),
                                               "runs": 1})


def test_bisection_of_a_non_monotone_predicate_keeps_a_true_bracket():
    """Two thresholds (survives below 0.3 and on (0.6, 0.8)): the bracket found is a passing and a failing size
    within tolerance of each other, one of the transitions."""
    def survives(x):
        return x < 0.3 or 0.6 < x < 0.8

    t = bisect(survives, 0.0, 1.0, max_evaluations=12)
    lo, hi = t.bracket
    assert survives(lo) and not survives(hi) and abs(hi - lo) == 2.0 ** -10
    assert min(abs(lo - s) for s in (0.3, 0.6, 0.8)) < 1e-3


def test_three_d_is_a_free_floating_base_and_the_torso_the_heaviest_body():
    """Lateral pushes for DURUS flat (floating, nothing holds it laterally), not for RABBIT (planar) nor DURUS on
    its boom (floating, held in y). The torso pushed and made heavier: RABBIT's base, DURUS's body above the waist
    joints (30 kg), not its pelvis (the base, 4 kg)."""
    from hybridc.pipeline import Pipeline
    from hybridc.simulate.robustness import is_3d, torso

    def system(name):
        spec, mb = Pipeline(os.path.join(ROOT, "specs", name), quiet=True).front()
        return Pipeline.system(spec, mb)

    durus, rabbit = system("durus_flat.yaml"), system("rabbit.yaml")
    assert is_3d(durus)
    assert not is_3d(rabbit) and not is_3d(system("durus_heeltoe.yaml"))
    assert rabbit.model.coordinates[torso(rabbit)] == "BaseRotY"
    assert durus.model.coordinates[torso(durus)] == "WaistPitch"


@pytest.fixture(scope="module")
def rabbit_trials(rabbit, rabbit_solution):
    pytest.importorskip("mujoco")
    from hybridc.simulate.mujoco_run import MujocoWalk
    from hybridc.simulate.robustness import Trials
    return Trials(MujocoWalk(rabbit.system, rabbit.problem, rabbit.kernels, rabbit_solution.x), steps=3)


def test_rabbit_tiny_push_survives_huge_push_falls(rabbit_trials):
    """3 steps in MuJoCo: a 0.5 N s push in step 2 leaves RABBIT walking, 60 N s (about 2 m/s for its 32 kg)
    throws it over."""
    from hybridc.simulate.robustness import Disturbance
    assert rabbit_trials.survives(Disturbance(push=(0.5, 0.0, 0.0)))
    assert not rabbit_trials.survives(Disturbance(push=(60.0, 0.0, 0.0)))
    survived, status, completed, _ = rabbit_trials.results[Disturbance(push=(60.0, 0.0, 0.0))]
    assert completed >= 1 and "fell" in status


def test_a_pushed_robots_chattering_foot_lands_no_steps(rabbit_trials):
    """12 N s forward: RABBIT stumbles and falls, its feet chattering on the floor; no touchdown is taken within a
    quarter of the step's duration (taken at every control step without MuJoCo advancing, it looped forever)."""
    from hybridc.simulate.mujoco_run import MIN_SWING, Push
    trials = rabbit_trials
    run = trials.walk.run(10, push=Push((12.0, 0.0, 0.0), trials.torso, step=2, delay=trials.push_delay))
    assert run.fell and run.steps_completed < 10 and run.simulated_s < 3.0
    assert all(r.period_s >= MIN_SWING * run.optimised["period_s"] for r in run.records)


def test_rabbit_plant_variations(rabbit_trials):
    """A 5 mm terrace: the first footfall lands on the old level, the next ones on the new; the mass and μ
    variations are the model's, the controller's model unchanged."""
    import mujoco
    from hybridc.simulate.robustness import Disturbance
    trials, walk = rabbit_trials, rabbit_trials.walk
    up = trials.model(Disturbance(step=0.005))
    assert len(up.ground) == 2 and up.ground_low == 0.0
    run = walk.run(3, model=up)
    assert run.completed, run.status
    m, d = up.model, mujoco.MjData(up.model)
    a = run.arrays
    landed = []  # the height of the foot that just landed: the higher of the two right after a touchdown
    for i in np.nonzero(np.diff(a["step"]))[0] + 1:  # the first sample after each touchdown
        d.qpos[:] = a["q"][i]
        mujoco.mj_kinematics(m, d)
        landed.append(max(min(d.geom_xpos[g][2] for g, b in up.geom_body.items() if b == body)
                          for body in set(up.geom_body.values())))
    # which level a foot landed on: MuJoCo's soft contact lets it sink in by a millimetre or two
    assert landed[0] == pytest.approx(0.0, abs=2.5e-3)
    assert landed[1:] == pytest.approx([0.005] * (len(landed) - 1), abs=2.5e-3)
    heavy = trials.model(Disturbance(mass=50.0))
    base = walk.nominal.body_of_joint[trials.torso]
    assert heavy.model.body_mass[base] == pytest.approx(1.5 * walk.nominal.model.body_mass[base])
    assert np.allclose(heavy.model.body_mass[base + 1:], walk.nominal.model.body_mass[base + 1:])
    slippery = trials.model(Disturbance(friction=0.2))
    assert np.all(slippery.model.geom_friction[:, 0] == 0.2)
    assert trials.model(Disturbance()) is None and walk.mm is up  # the last run's plant, until the next run


def test_robustness_needs_mujoco_engine(capsys):
    from hybridc.cli import main
    assert main(["simulate", "no-such-result", "--robustness"]) == 2
    assert "--engine mujoco" in capsys.readouterr().err


def test_report_lines():
    from hybridc.report.html import _robustness_section
    block = {"steps": 20, "bisections": 2, "runs": 5, "wall_s": 50.0, "wall_per_run_s": 10.0,
             "nominal": {"survives": True, "status": "completed"},
             "figures": {"push_forward": {"label": "push forward on the torso", "unit": "N s", "bracket": [4.0, 8.0],
                                          "runs": 3},
                         "friction": {"label": "smallest foot friction μ", "unit": "μ", "bracket": [0.15, None],
                                      "runs": 2}}}
    section = _robustness_section(block)
    assert section["lines"] == ["push forward on the torso: 4 N s survived, 8 N s fell (3 runs)",
                                "smallest foot friction μ: survives the whole bracket, to μ 0.15 (a bound only) (2 runs)"]
    assert "5 runs" in section["head"]


def test_library_row_keeps_a_points_figures(tmp_path):
    """A sweep's point on which --robustness ran: its row (library.yaml, the library's report) has the values."""
    import json

    from hybridc.sweep.point import read_row
    (tmp_path / "gait.yaml").write_text("{}\n")
    np.savez(tmp_path / "trajectories.npz", **{"stance/u": np.array([[1.0, -2.0]])})
    summary = {"success": True, "iterations": 3, "robustness": {"figures": {
        "push_forward": {"value": 4.0, "unit": "N s", "bracket": [4.0, 8.0]}}}}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    assert read_row(str(tmp_path))["robustness"] == {"push_forward": {"value": 4.0, "unit": "N s"}}
    del summary["robustness"]
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    assert "robustness" not in read_row(str(tmp_path))
