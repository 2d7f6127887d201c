"""Robustness figures of a solved gait in MuJoCo: the largest disturbance of each kind that the closed loop
survives, found by bisection. `hybridc simulate RESULT --engine mujoco --robustness`.

A run survives when it walks all its steps (20 by default) without a fall, as mujoco_run.py judges a fall: the
centre of mass too low, a phase variable that stalls, or MuJoCo's integration failing. The plant is disturbed,
the controller is not: it keeps the nominal gait, model and event-based law.

* push forward / backward (N s): a horizontal impulse on the torso (the heaviest body) at its centre of mass along
  ±world x, spread over `PUSH_DURATION` and centred in the middle of step 2;
* push left / right (N s): the same along ±world y, for a 3-D robot only (a floating base that nothing holds
  laterally);
* step up / down (m): the ground beyond a line across world x, just in front of where the first step's swing
  foot lands on the orbit, raised or lowered: every footfall after the first is on the new level (a foot longer
  than the step straddles the edge);
* torso mass + / − (%): the torso's mass and inertia scaled by 1 ± e from the start;
* friction (μ): every contact's μ lowered from the spec's; the figure is the smallest μ survived.

Bisection assumes that survival is monotone in the disturbance's size: survived up to a threshold, not beyond.
A closed loop need not be (a push can happen to help, a run can fall at one size and not at a larger one by
landing its feet differently); the bracket found is then one threshold of possibly several, and the runs made
(`trials`) show which sizes were tried.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import BuildError
from .mujoco_model import Terrace, build_model
from .mujoco_run import Push

PUSH_DURATION = 0.05  # s: the push's impulse spread over 50 control periods
PUSH_SPEED = 1.0  # m/s: the push bracket's top, the impulse that would give the whole robot this speed
STEP_FRACTION = 0.1  # the ground-step bracket's top, of the lowest centre-of-mass height on the orbit
MASS_BRACKET = {"+": 300.0, "-": 99.0}  # % of the torso's mass
EDGE_CLEARANCE = 0.02  # m in front of the first footfall's foremost contact sphere


@dataclass
class Threshold:
    """What a bisection found: `value` is the passing end of the last bracket (the largest disturbance survived,
    or the smallest μ), `bracket` = (passing, failing). A failing end of None: the whole bracket survived (the
    value is a lower bound); a passing end of None: its passing end already failed."""

    value: float | None
    bracket: tuple
    start: tuple  # the bracket given
    trials: list = field(default_factory=list)  # [(size, survived)] in the order tried

    @property
    def status(self) -> str:
        if self.bracket[0] is None:
            return "fails at the bracket's passing end"
        if self.bracket[1] is None:
            return "survives the whole bracket"
        return "bracketed"


def bisect(survives: Callable[[float], bool], passing: float, failing: float, *, tolerance: float = 0.0,
           max_evaluations: int = 8) -> Threshold:
    """The threshold between `passing` (expected to survive) and `failing` (expected not to) of a predicate that
    is monotone on the segment between them: both ends are tried first, then the middle of the bracket, until
    the bracket is at most `tolerance` wide or `max_evaluations` calls (the two ends included) are spent.
    `passing` may be above `failing` (a smallest μ survived)."""
    out = Threshold(None, (passing, failing), (passing, failing))

    def test(x) -> bool:
        ok = bool(survives(x))
        out.trials.append((float(x), ok))
        return ok

    if not test(passing):
        out.bracket = (None, passing)
        return out
    if max_evaluations < 2:
        out.value, out.bracket = passing, (passing, None)  # the failing end untried: a lower bound only
        return out
    if test(failing):
        out.value, out.bracket = failing, (failing, None)
        return out
    lo, hi = passing, failing
    while abs(hi - lo) > tolerance and len(out.trials) < max_evaluations:
        mid = 0.5 * (lo + hi)
        if test(mid):
            lo = mid
        else:
            hi = mid
    out.value, out.bracket = lo, (lo, hi)
    return out


# -- the disturbances in MuJoCo ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Disturbance:
    """One run's disturbance: a push (world impulse, N s), a ground step (m), the torso's mass change (%), μ."""

    push: tuple = (0.0, 0.0, 0.0)
    step: float = 0.0
    mass: float = 0.0
    friction: float | None = None


@dataclass(frozen=True)
class Figure:
    name: str
    label: str  # for the report
    unit: str
    passing: float
    failing: float
    disturbance: Callable  # size -> Disturbance


def is_3d(system) -> bool:
    """A floating base that no domain holds laterally (a boom's `hold: [y]` or a held BasePosY keep a floating
    base in the sagittal plane): lateral pushes make sense."""
    if system.model.base != "floating":
        return False
    y = system.model.coordinates.index("BasePosY")
    return not any(1 in h.axes for d in system.domains for h in d.holds) and \
        not any(j == y for d in system.domains for _, j in d.holonomic_coordinates)


def torso(system) -> int:
    """The coordinate whose body is the torso: the heaviest body (RABBIT's torso, the base; DURUS's torso above
    the waist joints, not its pelvis, the base)."""
    joints = system.model.joints
    return max(range(len(joints)), key=lambda i: joints[i].mass)


def forward(walk) -> float:
    """+1 if the optimised step moves the base towards +world x, else -1."""
    loop = walk.loop
    return 1.0 if loop.domains[-1].nodes_q[-1][0] >= loop.domains[0].nodes_q[0][0] else -1.0


def figures(walk, *, three_d: bool) -> list:
    """The figures of a gait (a MujocoWalk), their brackets scaled by the robot: pushes up to the impulse giving
    the whole robot `PUSH_SPEED`, ground steps up to `STEP_FRACTION` of the lowest centre-of-mass height, μ from
    the spec's down to 0."""
    import mujoco
    mass = float(mujoco.mj_getTotalmass(walk.nominal.model))
    push, height = PUSH_SPEED * mass, STEP_FRACTION * walk.min_com
    ahead = forward(walk)
    mu = min(s.friction for s in walk.nominal.contact_sets.values())
    out = [Figure("push_forward", "push forward on the torso", "N s", 0.0, push,
                  lambda p: Disturbance(push=(ahead * p, 0.0, 0.0))),
           Figure("push_backward", "push backward on the torso", "N s", 0.0, push,
                  lambda p: Disturbance(push=(-ahead * p, 0.0, 0.0)))]
    if three_d:
        out += [Figure("push_left", "push to the left (+y) on the torso", "N s", 0.0, push,
                       lambda p: Disturbance(push=(0.0, p, 0.0))),
                Figure("push_right", "push to the right (−y) on the torso", "N s", 0.0, push,
                       lambda p: Disturbance(push=(0.0, -p, 0.0)))]
    out += [Figure("step_up", "ground step up", "m", 0.0, height, lambda h: Disturbance(step=h)),
            Figure("step_down", "ground step down", "m", 0.0, height, lambda h: Disturbance(step=-h)),
            Figure("mass_plus", "torso mass +", "%", 0.0, MASS_BRACKET["+"], lambda e: Disturbance(mass=e)),
            Figure("mass_minus", "torso mass −", "%", 0.0, MASS_BRACKET["-"], lambda e: Disturbance(mass=-e)),
            Figure("friction", "smallest foot friction μ", "μ", mu, 0.0,
                   lambda m: Disturbance() if m == mu else Disturbance(friction=m))]
    return out


class Trials:
    """Runs of a gait in MuJoCo under disturbances, each run once (the undisturbed one is shared by every
    figure): `survives(disturbance)`."""

    def __init__(self, walk, steps: int = 20):
        self.walk, self.steps = walk, steps
        loop = walk.loop
        self.push_delay = max(0.0, 0.5 * loop.period - 0.5 * PUSH_DURATION)
        self.edge, self.forward = self._edge()
        self.torso = torso(walk.system)
        self.results: dict = {}  # Disturbance -> (survived, status, steps completed, wall s)

    def _edge(self) -> tuple:
        """(x of the terrace's edge, the walking direction along x): `EDGE_CLEARANCE` in front of the foremost
        contact sphere of the swing foot where it lands at the end of the optimised step."""
        import mujoco
        walk = self.walk
        m = walk.nominal.model
        d = mujoco.MjData(m)
        d.qpos[:] = walk.loop.gait_guard_state()[0]
        mujoco.mj_kinematics(m, d)
        ahead = forward(walk)
        last = len(walk.loop.domains) - 1  # the touchdown that ends the step, else the cycle's other touchdown
        body = walk.guard_body.get(last, next(iter(walk.guard_body.values()), None))
        if body is None:
            raise BuildError(f"{walk.system.name} has no touchdown (an edge with an impact on a guard point): no "
                             "footfall to place a ground step under")
        xs = [ahead * float(d.geom_xpos[g][0]) for g, b in walk.nominal.geom_body.items() if b == body]
        return ahead * (max(xs) + EDGE_CLEARANCE), int(ahead)

    def model(self, dist: Disturbance):
        """The plant of a disturbance (None: the nominal one)."""
        if dist.step == 0.0 and dist.mass == 0.0 and dist.friction is None:
            return None
        w = self.walk
        terrace = Terrace(self.edge, dist.step, self.forward) if dist.step else None
        return build_model(w.system, w.loop.problem, terrace=terrace,
                           mass_scale={self.torso: 1.0 + dist.mass / 100.0}, friction=dist.friction)

    def survives(self, dist: Disturbance) -> bool:
        if dist not in self.results:
            push = Push(dist.push, self.torso, step=2, delay=self.push_delay, duration=PUSH_DURATION) \
                if any(dist.push) else None
            t0 = time.perf_counter()
            run = self.walk.run(self.steps, model=self.model(dist), push=push)
            self.results[dist] = (run.completed, run.status, run.steps_completed, time.perf_counter() - t0)
        return self.results[dist][0]


def robustness(walk, *, steps: int = 20, bisections: int = 5, names=None, progress=None) -> dict:
    """Every figure of a gait (a MujocoWalk), each a bisection of `bisections` halvings after its two ends, as the
    summary's `robustness` block. `names`: only these figures, in this order; `progress(block, name)` after each
    figure, with the block as far as it goes."""
    if walk.system.model.base == "fixed":
        raise BuildError(f"{walk.system.name} has a fixed base: it does not walk, and has no robustness figures")
    trials = Trials(walk, steps)
    three_d = is_3d(walk.system)
    chosen = figures(walk, three_d=three_d)
    if names is not None:  # in the order given
        chosen = sorted((f for f in chosen if f.name in names), key=lambda f: list(names).index(f.name))
    t0 = time.perf_counter()
    nominal = trials.survives(Disturbance())
    block = {"steps": steps, "bisections": bisections, "three_d": three_d,
             "nominal": {"survives": nominal, "status": trials.results[Disturbance()][1],
                         "wall_s": trials.results[Disturbance()][3]},
             "torso": {"body": walk.system.model.joints[trials.torso].name,
                       "mass_kg": float(walk.system.model.joints[trials.torso].mass)},
             "settings": {"push_duration_s": PUSH_DURATION, "push_step": 2, "push_delay_s": trials.push_delay,
                          "push_bracket_speed_mps": PUSH_SPEED, "terrace_edge_x_m": trials.edge,
                          "edge_clearance_m": EDGE_CLEARANCE, "step_bracket_of_com": STEP_FRACTION},
             "assumption": "survival monotone in the disturbance's size", "figures": {}}
    for f in chosen:
        before = len(trials.results)
        size = bisect(lambda x, f=f: trials.survives(f.disturbance(x)), f.passing, f.failing,
                      max_evaluations=bisections + 2)
        runs = [trials.results[f.disturbance(x)] for x, _ in size.trials]
        entry = {"label": f.label, "unit": f.unit, "value": size.value, "bracket": list(size.bracket),
                 "start_bracket": list(size.start), "status": size.status, "bisections": bisections,
                 "runs": len(trials.results) - before,
                 "trials": [[x, ok, r[2]] for (x, ok), r in zip(size.trials, runs)],
                 "first_failure": next((r[1] for (_, ok), r in zip(size.trials, runs) if not ok), None)}
        block["figures"][f.name] = entry
        if progress is not None:
            progress(block, f.name)
    walls = [r[3] for r in trials.results.values()]
    full = [r[3] for r in trials.results.values() if r[0]]  # the runs that walked every step
    block.update(runs=len(walls), wall_s=time.perf_counter() - t0, wall_per_run_s=float(np.mean(walls)),
                 wall_per_full_run_s=float(np.mean(full)) if full else None)
    return block


def _size(x, unit) -> str:
    if x is None:
        return "–"
    return f"{x:.3g} {unit}" if unit != "μ" else f"μ {x:.3g}"


def describe_figure(e: dict) -> str:
    """One line: the figure, what survived and what fell, the runs."""
    unit, (ok, bad) = e["unit"], e["bracket"]
    if ok is None:
        text = f"falls already at {_size(bad, unit)}"
    elif bad is None:
        text = f"survives the whole bracket, to {_size(ok, unit)} (a bound only)"
    else:
        text = f"{_size(ok, unit)} survived, {_size(bad, unit)} fell"
    return f"{e['label']}: {text} ({e['runs']} run{'' if e['runs'] == 1 else 's'})"


def headline(block: dict) -> str:
    """What was measured and what it cost, in a few words."""
    text = (f"for {block['steps']} steps, by bisection ({block['bisections']} halvings after the bracket's ends): "
            f"{block['runs']} runs, {block['wall_s']:.0f} s, {block['wall_per_run_s']:.1f} s per run"
            + (f" ({block['wall_per_full_run_s']:.1f} s for one that walks every step)"
               if block.get("wall_per_full_run_s") else ""))
    if not block["nominal"]["survives"]:
        text += f"; the undisturbed gait does not survive: {block['nominal']['status']}"
    return text


def describe(block: dict) -> list:
    """Lines for the terminal."""
    return [f"robustness in MuJoCo {headline(block)}"] + ["  " + describe_figure(e) for e in block["figures"].values()]
