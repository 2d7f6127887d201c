"""Footsteps (hybridc/gait/footsteps.py): where the feet land, found from the hybrid system's contacts and
relabellings, and the step length and signed width between consecutive landings, for a one-domain planar gait
(RABBIT, solved) and a two-domain 3-D one (DURUS flat-footed, its layout with configurations put in by hand, so
that the feet stand apart or cross). The report's top view of them is in tests/test_report.py."""
from __future__ import annotations

import numpy as np
import pytest

from hybridc.gait.footsteps import figures, footprints, footsteps, landings
from hybridc.model.numeric import PinocchioModel


def test_rabbit_steps_from_foot_to_foot(rabbit, rabbit_solution):
    """One domain, legs swapped at the impact: one footstep a cycle, as long as the swing foot's lead over the
    stance foot at the impact and as the base's travel; the point feet are on the mid-plane, so no width."""
    system, problem, x = rabbit.system, rabbit.problem, rabbit_solution.x
    steps = footsteps(system, problem, x)
    assert [(s.edge, s.domain) for s in steps] == [("left_strike", "right_stance")]
    dom = system.domains[0]
    q_end = x[problem.node_slices[(0, dom.intervals)]["q"]]
    q_start = x[problem.node_slices[(0, 0)]["q"]]
    num = PinocchioModel(system.model)
    left, right = system.points["left_foot"], system.points["right_foot"]
    lead = num.point(q_end, left.link, left.offset)[0] - num.point(q_end, right.link, right.offset)[0]
    travel = q_end[system.model.index("BasePosX")] - q_start[system.model.index("BasePosX")]
    assert lead > 0.1
    assert steps[0].length == pytest.approx(lead, abs=1e-4)  # but for the stance foot's drift (1e-5 m)
    assert steps[0].length == pytest.approx(travel, abs=1e-6)
    assert steps[0].width is None and not steps[0].crossed
    fig = figures(steps)
    assert fig["step_width_m"] is None and fig["feet_crossed"] is False
    # the first cycle's stance foot is the right one; the next cycle's, after the swap, the left: one physical
    # body each, landing in turn
    events = landings(footprints(system, problem, x, cycles=3))
    assert len({p.body for p, _ in events}) == 2
    assert [p.body for p, _ in events][::2] == [events[0][0].body] * len(events[::2])


def _strike_at(durus, q_plus, advance: float) -> np.ndarray:
    """The DURUS fixture's initial guess with double support standing still at q_plus, and single support
    starting there and ending at the strike's q- (R q- = q_plus, BasePosX `advance` ahead): a cycle that steps
    `advance` forward, whatever the feet do in between."""
    system, problem = durus.system, durus.problem
    ds, ss = system.domains
    strike = system.edge_from(ss.index)
    R = np.asarray(strike.relabel)
    q_plus = np.asarray(q_plus, dtype=float)
    q_minus = R.T @ q_plus  # R is a signed permutation: R⁻¹ = Rᵀ
    q_minus[system.model.index("BasePosX")] += advance
    x = durus.x0.copy()
    for i in range(ds.nodes):
        x[problem.node_slices[(ds.index, i)]["q"]] = q_plus
    x[problem.node_slices[(ss.index, 0)]["q"]] = q_plus
    x[problem.node_slices[(ss.index, ss.intervals)]["q"]] = q_minus
    return x


@pytest.mark.parametrize("lateral", [-0.12, 0.05])
def test_durus_step_width_is_signed_by_the_stance_side(durus, lateral):
    """Double support (both feet), single support (the right foot), the strike swaps the legs and mirrors y.
    The right foot lands at y = `lateral` (the world's y = 0 is the mirror plane of the cycle), so the left
    foot landed one step before at -`lateral`: the width from the left stance foot is -2 lateral, positive when
    the right foot is on the right (y < 0), negative, and flagged, when the feet cross."""
    system, problem = durus.system, durus.problem
    mb = system.model
    num = PinocchioModel(mb)
    ds = system.domains[0]
    right = next(c.point for c in ds.contacts if c.name == "stance_foot")
    q_plus = durus.x0[problem.node_slices[(ds.index, 0)]["q"]].copy()
    q_plus[mb.index("BasePosY")] = 0.0
    q_plus[mb.index("BasePosY")] = lateral - num.point(q_plus, right.link, right.offset)[1]
    assert num.point(q_plus, right.link, right.offset)[1] == pytest.approx(lateral)
    x = _strike_at(durus, q_plus, advance=0.2)
    steps = footsteps(system, problem, x)
    assert [(s.edge, s.domain) for s in steps] == [("strike", "double_support")]
    step = steps[0]
    assert step.length == pytest.approx(0.2, abs=1e-9)
    assert step.width == pytest.approx(-2 * lateral, abs=1e-9)
    assert step.crossed is (lateral > 0)
    fig = figures(steps)
    assert fig["feet_crossed"] is (lateral > 0)
    assert fig["step_width_m"] == pytest.approx(-2 * lateral, abs=1e-9)
    assert fig["footsteps"] == [step.to_dict()]
    # the feet alternate sides in the world as they do physically
    events = landings(footprints(system, problem, x, cycles=3))
    sides = [p.side for p, _ in events]
    assert sides == [(-1) ** (k + 1) for k in range(len(sides))]  # right (-1), left (+1), right ...
    ys = [pos[1] for _, pos in events]
    assert np.allclose(ys, [lateral * (-1) ** k for k in range(len(ys))], atol=1e-9)
