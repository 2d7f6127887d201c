"""MuJoCo as an independent engine (hybridc/simulate/mujoco_model.py, mujoco_run.py): its mass matrix, bias and
spring forces are pinocchio's on RABBIT and DURUS, the contact geometry is the spec's, and RABBIT walks 20 steps
in MuJoCo under hybridc's controller, with MuJoCo's contact in charge (too little friction and it falls)."""
from __future__ import annotations

import os

import numpy as np
import pytest

pytest.importorskip("mujoco")

from hybridc.model.mechanics import Mechanics  # noqa: E402
from hybridc.pipeline import Pipeline  # noqa: E402
from hybridc.simulate.mujoco_model import CONTACT_RADIUS, build_model, mass_matrix_and_bias  # noqa: E402
from hybridc.simulate.mujoco_run import MujocoWalk  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _system(name):
    """The hybrid system of a shipped spec, without its NLP (no symbolic work, no solve)."""
    spec, mb = Pipeline(os.path.join(ROOT, "specs", name), quiet=True).front()
    return Pipeline.system(spec, mb)


@pytest.fixture(scope="module")
def durus_system():
    return _system("durus_flat.yaml")


@pytest.fixture(scope="module")
def rabbit_walk(rabbit, rabbit_solution):
    walk = MujocoWalk(rabbit.system, rabbit.problem, rabbit.kernels, rabbit_solution.x)
    return walk, walk.run(20)


@pytest.mark.parametrize("name", ["rabbit.yaml", "durus_flat.yaml"])
def test_mass_matrix_bias_and_springs_match_pinocchio(name, durus_system):
    """On random states (far from any gait): MuJoCo's M(q) and bias c(q, dq) are pinocchio's CRBA and
    nonlinear effects to 1e-10, and its passive forces are minus the spec's spring-dampers k (q - rest) + d dq."""
    system = durus_system if name.startswith("durus") else _system(name)
    mm = build_model(system)
    mech = Mechanics(system)
    n = system.model.n
    rng = np.random.default_rng(7)
    for _ in range(10):
        q, dq = rng.uniform(-1.0, 1.0, n), rng.uniform(-3.0, 3.0, n)
        M, bias, passive = mass_matrix_and_bias(mm, q, dq)
        assert np.abs(M - mech.pin.mass_matrix(q)).max() < 1e-10
        assert np.abs(bias - mech.pin.bias(q, dq)).max() < 1e-10
        # hybridc's H = pinocchio's bias + the springs; MuJoCo keeps the springs apart, with the opposite sign
        H = mech.inverse_dynamics(q, dq, np.zeros(n))
        assert np.abs((bias - passive) - H).max() < 1e-10
    if system.springs:
        assert len(system.springs) == 2 and np.count_nonzero(mm.model.jnt_stiffness) == 2


def test_contact_geometry_is_the_specs(durus_system):
    """DURUS: a sphere at each corner of each sole (the spec's ZMP extents), friction 0.5, elliptic cone; RABBIT:
    one sphere at each point foot; the floor lowered by the spheres' radius."""
    import mujoco
    mm = build_model(durus_system)
    mb = durus_system.model
    assert sorted(len(s.points) for s in mm.contact_sets.values()) == [4, 4]
    right = mm.contact_sets[mb.links["RightFootContact"].joint]
    offsets = sorted((round(float(p[0] - right.points[0][0]), 6), round(float(p[1]), 6)) for p in right.points)
    xs = sorted({o[0] for o in offsets})
    assert xs[-1] - xs[0] == pytest.approx(0.3) and right.friction == 0.5
    assert mm.model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert mm.model.geom_pos[mm.floor][2] == pytest.approx(-CONTACT_RADIUS)
    rabbit = build_model(_system("rabbit.yaml"))
    assert sorted(len(s.points) for s in rabbit.contact_sets.values()) == [1, 1]
    assert rabbit.model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL


def test_rabbit_walks_20_steps_in_mujoco(rabbit_walk):
    """RABBIT from its orbit's start: 20 steps without falling; its first step is the optimised one (period and
    step length within 1 %); after MuJoCo's soft impacts it settles on a nearby cycle (measured: period 0.478 s
    against 0.428 s, step 0.328 m against 0.321 m), the stance foot slips less than a millimetre."""
    walk, run = rabbit_walk
    assert run.completed and not run.fell and run.steps_completed == 20, run.status
    opt = run.optimised
    first = run.records[0]
    assert abs(first.period_s - opt["period_s"]) < 0.01 * opt["period_s"]
    assert abs(first.step_length_m - opt["step_length_m"]) < 0.01 * opt["step_length_m"]
    for r in run.records:
        assert abs(r.period_s - opt["period_s"]) < 0.2 * opt["period_s"]
        assert abs(r.step_length_m - opt["step_length_m"]) < 0.05 * opt["step_length_m"]
        assert r.slip_m < 1e-3
        assert r.post_impact_distance is not None and r.post_impact_distance < 0.5
    assert first.peak_torque < 1.2 * opt["peak_torque"]
    assert run.controller == {"right_stance": "io"}
    # the recorded motion is MuJoCo's: the legs swap at every touchdown, the base moves 20 steps forward
    a = run.arrays
    assert a["q"].shape[1] == 7 and np.all(np.diff(a["t"]) > 0)
    assert a["q"][-1, 0] - a["q"][0, 0] == pytest.approx(sum(r.step_length_m for r in run.records), rel=0.02)
    # the floor's force on each foot's sphere (report.html's viewer draws it): up, the weight on average over
    # the walk, on the spheres' recorded places
    f, p = a["contact_force"], a["contact_position"]
    assert f.shape == p.shape == (len(a["t"]), 2, 3) and f[..., 2].min() > -1e-6
    weight = walk.mb.total_mass * walk.system.gravity
    assert f[..., 2].sum(axis=1).mean() == pytest.approx(weight, rel=0.05)
    assert np.all(p[f[..., 2] > 1.0][:, 2] < 2e-3)  # a sphere pushed on is on the floor


def test_touchdown_is_mujocos_contact(rabbit_walk):
    """At every recorded step change the new stance foot's contact sphere is on the floor in MuJoCo."""
    import mujoco
    walk, run = rabbit_walk
    m = walk.mm.model
    d = mujoco.MjData(m)
    a = run.arrays
    changes = np.nonzero(np.diff(a["step"]))[0] + 1
    assert len(changes) == 20  # the run goes on for the post-impact state after the last touchdown
    floor = -CONTACT_RADIUS
    for i in changes:
        d.qpos[:] = a["q"][i]
        mujoco.mj_kinematics(m, d)
        heights = sorted(d.geom_xpos[g][2] - CONTACT_RADIUS - floor for g in walk.mm.geom_body)
        assert heights[0] < 2e-3 and heights[1] < 0.02  # both feet near the ground just after a touchdown


def test_too_little_friction_in_mujoco_and_rabbit_falls(rabbit, rabbit_solution):
    """MuJoCo's contact decides: with μ = 0.05 instead of 0.6 the stance foot slides away and RABBIT falls."""
    walk = MujocoWalk(rabbit.system, rabbit.problem, rabbit.kernels, rabbit_solution.x)
    walk.mm.model.geom_friction[:, 0] = 0.05
    run = walk.run(3)
    assert run.fell and not run.completed and run.steps_completed < 3
    assert "step" in run.status


def test_report_section(rabbit_walk):
    from hybridc.report.html import _mujoco_section
    run = rabbit_walk[1]
    section = _mujoco_section(run.to_dict())
    assert len(section["rows"]) == 20 and section["cls"] == "ok"
    assert section["timestep"] == "0.5 ms" and "eq. (19)" in section["controllers"]
