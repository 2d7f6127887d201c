"""A solved gait walking in MuJoCo: `hybridc simulate RESULT --engine mujoco`.

The plant is MuJoCo (mujoco_model.py: its own multibody dynamics, soft contact, impacts and integrator); hybridc
only provides the controller, as on a robot: at every control step the state (qpos, qvel) is read, taken to
the model's labels (q = T qpos with T the product of the relabellings R of the edges passed so far, eq. 15),
the domain's controller (eq. 19 or the QP, closed_loop.Domain.solve: the phase variable and the outputs of
the gait) gives the torques, and Tᵀ B u goes to the motors until the next control step, `CONTROL_DT` later
(a 1 kHz controller, zero-order hold).

Domains switch as follows. An edge with an impact (a touchdown) is taken when MuJoCo reports a contact between
the floor and the body that carries the edge's guard point; an edge without (a lift-off: the rear foot's normal
force reaching 0) when the controller's own guard, evaluated on MuJoCo's state, crosses 0 in its direction.
As in the closed loop, a guard is armed once the phase variable has covered `arm` of the domain's range, and
not before the domain has lasted one control period. A touchdown also needs its foot to have left the floor in
the domain, and the domain to have lasted `MIN_SWING` of its optimised duration: a foot that stays down or
chatters on the floor while the robot falls (after a push) lands no step.

Per step (a cycle of the domains, ended by the touchdown that closes it): period, step length (the displacement
of the free base coordinates, as the optimised gait's step length), the distance of the post-impact state
(`SETTLE` after the touchdown, when MuJoCo's soft impact is over) to the first step's, the peak commanded
torque against its bound, the foot slip (horizontal drift of the stance foot's contact spheres while it is the
stance foot) and whether the robot fell (the centre of mass below `FALL_HEIGHT` of its lowest height on the
optimised orbit, the phase variable stalling, or MuJoCo's integration failing).

A run can be disturbed (robustness.py): on a plant other than the nominal one (`model`, a variation of
mujoco_model.build_model) and with a `Push` on the torso; the controller keeps the nominal gait and model.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ..hybrid.system import relabel_permutation
from .closed_loop import ClosedLoop
from .run import controller_summary
from .event_law import from_block
from .mujoco_model import CONTACT_RADIUS, SOLIMP, SOLREF, TIMESTEP, build_model, import_mujoco

SETTLE = 0.01  # s after a touchdown: the post-impact state
FALL_HEIGHT = 0.7  # of the lowest centre-of-mass height on the optimised orbit
RECORD_DT = 0.005  # s between recorded samples (and the checks of falling, slip and a finite state)
CONTROL_DT = 0.001  # s: the controller's period, 2 MuJoCo steps
MIN_SWING = 0.25  # of a domain's optimised duration, before its touchdown counts


@dataclass
class StepRecord:
    step: int
    period_s: float
    step_length_m: float
    post_impact_distance: float | None  # to the first step's post-impact state (max-norm, free coordinates out)
    peak_torque: float  # largest |u_j| / bound_j commanded in the step, as a fraction of the bound
    peak_torque_joint: str  # the physical joint
    peak_torque_value: float
    peak_torque_bound: float
    slip_m: float  # horizontal drift of the stance foot while it was the stance foot


@dataclass(frozen=True)
class Push:
    """A push on the body of coordinate `body` (the torso) at its centre of mass: the world-frame `impulse` (N s)
    spread evenly over `duration` s, starting `delay` s after the touchdown that starts step `step` (from the run's
    start if 1)."""

    impulse: tuple
    body: int = 0
    step: int = 2
    delay: float = 0.0
    duration: float = 0.05


@dataclass
class MujocoRun:
    steps: int
    steps_completed: int = 0
    status: str = "completed"
    fell: bool = False
    records: list = field(default_factory=list)
    controller: dict = field(default_factory=dict)  # domain -> 'io' | 'qp'
    qp: dict = field(default_factory=dict)  # domain -> run.controller_summary's entry, for the QP's domains
    optimised: dict = field(default_factory=dict)  # period_s, step_length_m, peak_torque of the gait
    mujoco_version: str = ""
    simulated_s: float = 0.0
    wall_s: float = 0.0
    physics_s: float = 0.0  # inside mj_step
    controller_s: float = 0.0
    event_law: bool = False  # the gait's event-based law applied at the touchdowns
    corrections: list = field(default_factory=list)  # max |δα| the law set at each touchdown
    arrays: dict = field(default_factory=dict, repr=False)

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    def to_dict(self) -> dict:
        d = {k: v for k, v in asdict(self).items() if k != "arrays"}
        d["settings"] = {"timestep_s": TIMESTEP, "solref": list(SOLREF), "solimp": list(SOLIMP),
                         "contact_radius_m": CONTACT_RADIUS, "integrator": "implicitfast", "settle_s": SETTLE,
                         "control_period_s": CONTROL_DT, "control": "zero-order hold"}
        d["wall_per_simulated_s"] = self.wall_s / self.simulated_s if self.simulated_s else None
        return d


class MujocoWalk:
    """A gait's controller on MuJoCo. `controller` as in ClosedLoop ('io', 'qp' or None for per domain)."""

    def __init__(self, system, problem, library, x, *, controller=None, epsilon=None, arm: float = 0.5,
                 max_duration: float = 3.0, law: dict | None = None):
        self.mj = import_mujoco()
        self.loop = ClosedLoop(system, problem, library, x, controller=controller, epsilon=epsilon, arm=arm,
                               max_duration=max_duration)
        if law is not None:  # the event-based law as the gait keeps it (event_law.py), applied at each touchdown
            self.loop.law = from_block(law, self.loop)
        self.nominal = self.mm = build_model(system, problem)
        self.system, self.mb = system, system.model
        self.n = self.mb.n
        # per domain, the torque bounds of its actuated coordinates (an unbounded one is never a peak: |u|/∞ = 0)
        self.domain_bounds = [(d.u_lower, d.u_upper) for d in self.loop.domains]
        # the guard point's body of every impact edge, and the stance contact's of every domain
        self.guard_body = {}
        for k, d in enumerate(self.loop.domains):
            e = self.loop.edges[k].edge
            if e.impact and e.guard_point is not None:
                self.guard_body[k] = self.mb.links[e.guard_point.link].joint
        first = self.loop.domains[0].dom.contacts
        self.stance_body = self.mb.links[first[0].point.link].joint if first else None
        self._geoms = {}
        self.spheres = sorted(self.mm.geom_body)  # every contact sphere, in the order of the recorded arrays
        self._sphere_row = {g: k for k, g in enumerate(self.spheres)}
        self.min_com = self._min_com()

    def _min_com(self) -> float:
        return min(self._com(q) for d in self.loop.domains for q in d.nodes_q)

    def _com(self, q) -> float:
        d = self.mj.MjData(self.mm.model)
        d.qpos[:] = q
        self.mj.mj_kinematics(self.mm.model, d)
        self.mj.mj_comPos(self.mm.model, d)
        return float(d.subtree_com[0][2])

    # ---------------------------------------------------------------------------------------------------
    def _touching(self, d, body: int) -> bool:
        """A contact of the floor with a sphere of the physical body `body` (coordinate index)."""
        if not d.ncon:
            return False
        contact = d.contact  # one view of MuJoCo's contact list: each access builds it anew
        geom, dist = contact.geom, contact.dist
        for k in range(d.ncon):
            g1, g2 = int(geom[k][0]), int(geom[k][1])
            ground = self.mm.ground
            other = g2 if g1 in ground else g1 if g2 in ground else None
            if other is not None and dist[k] < 0 and self.mm.geom_body.get(other) == body:
                return True
        return False

    def _spheres(self, d, body: int) -> np.ndarray:
        """Mean world position of a body's contact spheres."""
        ids = self._geoms.get(body)
        if ids is None:
            ids = self._geoms[body] = [g for g, b in self.mm.geom_body.items() if b == body]
        return d.geom_xpos[ids].sum(axis=0) / len(ids)

    def _contact_forces(self, d) -> np.ndarray:
        """(spheres, 3): the floor's force on each contact sphere, world frame (MuJoCo's contact force acts on
        geom2 along the frame's normal, which points from geom1 to geom2)."""
        out = np.zeros((len(self.spheres), 3))
        if not d.ncon:
            return out
        contact = d.contact
        geom, frame = contact.geom, contact.frame
        f6 = np.zeros(6)
        for k in range(d.ncon):
            g1, g2 = int(geom[k][0]), int(geom[k][1])
            if self.mm.floor not in (g1, g2):
                continue
            other = g2 if g1 == self.mm.floor else g1
            row = self._sphere_row.get(other)
            if row is None:
                continue
            self.mj.mj_contactForce(self.mm.model, d, k, f6)
            f = np.asarray(frame[k]).reshape(3, 3).T @ f6[:3]
            out[row] += f if other == g2 else -f
        return out

    def run(self, steps: int = 20, *, model=None, push: Push | None = None) -> MujocoRun:
        """`steps` steps from the orbit's start; on `model` (a MujocoModel of the same system) instead of the
        nominal plant, and with a `push` on the torso."""
        if model is not None or self.mm is not self.nominal:
            self.mm, self._geoms = model or self.nominal, {}
            self.min_com = self._min_com()  # the centre of mass moves with the base's mass
        mj, m, loop, n = self.mj, self.mm.model, self.loop, self.n
        d = mj.MjData(m)
        out = MujocoRun(steps=steps, controller={dd.dom.name: dd.controller for dd in loop.domains},
                        event_law=loop.law is not None,
                        optimised={"period_s": loop.period, "step_length_m": self._optimised_step(),
                                   "peak_torque": self._optimised_peak()},
                        mujoco_version=mj.__version__)
        q0, dq0 = loop.gait_start()
        d.qpos[:], d.qvel[:] = q0, dq0
        mj.mj_forward(m, d)
        T = np.eye(n)
        perm = relabel_permutation(T)
        nstep = max(1, int(round(CONTROL_DT / m.opt.timestep)))
        free = loop.free
        keep = [i for i in range(n) if i not in free]
        k, armed, lifted, t_domain = 0, False, False, 0.0
        step_start_t, step_start_base = 0.0, d.qpos[free].copy()
        stance_ref = self._spheres(d, self.stance_body) if self.stance_body is not None else None
        slip, peak = 0.0, (0.0, "", 0.0, 0.0)
        settle_at, first_post = None, None
        pending = None  # the record of a finished step, waiting for its post-impact state
        rec_t, rec = -1.0, {"t": [], "q": [], "dq": [], "ctrl": [], "domain": [], "step": [],
                            "contact_position": [], "contact_force": []}
        budget_s = loop.max_duration * loop.period * (steps + 1) + 1.0
        # the push: its force, on its body, for a whole number of control periods from `push_at`
        pushed = self.mm.body_of_joint[push.body] if push is not None else None
        push_at = push.delay if push is not None and push.step <= 1 else None
        push_left = int(round(push.duration / CONTROL_DT)) if push is not None else 0
        push_force = np.asarray(push.impulse, float) / (max(push_left, 1) * CONTROL_DT) if push is not None else None
        fall_below = self.mm.ground_low + FALL_HEIGHT * self.min_com
        wall0 = time.perf_counter()
        ctrl_s = phys_s = 0.0

        def fail(why):
            out.status = f"step {out.steps_completed + 1}, domain {loop.domains[k].dom.name}: {why}"
            out.fell = True

        while out.steps_completed < steps or pending is not None:
            dom, edge = loop.domains[k], loop.edges[k]
            qm, dqm = T @ d.qpos, T @ d.qvel
            sample = d.time - rec_t >= RECORD_DT - 1e-9
            # the post-impact state, SETTLE after the touchdown
            if settle_at is not None and d.time >= settle_at:
                post = np.concatenate([qm[keep], dqm])
                if first_post is None:
                    first_post = post
                if pending is not None:
                    pending.post_impact_distance = float(np.abs(post - first_post).max())
                    pending = None
                settle_at = None
                stance_ref = self._spheres(d, perm[self.stance_body]) if self.stance_body is not None else None
            t1 = time.perf_counter()
            try:
                sol = dom.solve(qm, dqm)
            except np.linalg.LinAlgError as exc:
                fail(f"singular controller ({exc})")
                break
            ctrl_s += time.perf_counter() - t1
            armed = armed or (d.time > t_domain and dom.progress(qm) >= loop.arm)
            switch = False
            if k in self.guard_body:
                down = self._touching(d, perm[self.guard_body[k]])
                switch = armed and lifted and down and d.time - t_domain >= MIN_SWING * dom.T
                lifted = lifted or not down
            elif armed:
                switch = edge.direction * edge.value(qm, dqm, sol) >= 0
            if switch:
                T = edge.R @ T
                perm = relabel_permutation(T)
                if k == len(loop.domains) - 1 and loop.law is not None:
                    # the next step's α from MuJoCo's state at the touchdown, on (or within a soft contact's
                    # depth of) the section
                    delta = loop.law.correction(np.concatenate([qm, dqm]))
                    loop.set_correction(delta)
                    out.corrections.append(float(np.abs(delta).max()))
                if k == len(loop.domains) - 1:  # the touchdown that ends a step
                    base = d.qpos[free].copy()
                    step = StepRecord(out.steps_completed + 1, float(d.time - step_start_t),
                                      float(np.linalg.norm(base - step_start_base)), None, *peak, slip)
                    out.records.append(step)
                    out.steps_completed += 1
                    pending = step if out.steps_completed > 1 else None  # the first is the reference
                    if out.steps_completed == 1:
                        step.post_impact_distance = 0.0
                    step_start_t, step_start_base = float(d.time), base
                    if push is not None and out.steps_completed == push.step - 1:
                        push_at = float(d.time) + push.delay
                    slip, peak = 0.0, (0.0, "", 0.0, 0.0)
                    settle_at = float(d.time) + SETTLE
                k = (k + 1) % len(loop.domains)
                armed, lifted, t_domain = False, False, float(d.time)
                if loop.domains[k].qp is not None:
                    loop.domains[k].qp.reset()
                continue
            if d.time - t_domain > loop.max_duration * dom.T + 0.05:
                fail(f"no guard within {loop.max_duration:g} x the domain's duration (the phase variable stalls)")
                break
            if sample:
                if not (np.all(np.isfinite(qm)) and np.all(np.isfinite(dqm))):
                    fail("MuJoCo's state is not finite")
                    break
                com = float(d.subtree_com[0][2])
                if com < fall_below:
                    fail(f"fell: the centre of mass at {com:.3f} m, below {FALL_HEIGHT:g} x its lowest on the "
                         f"orbit ({self.min_com:.3f} m) above the lowest ground")
                    break
                if d.time > budget_s:
                    fail("ran out of simulated time")
                    break
                if stance_ref is not None and settle_at is None:
                    now = self._spheres(d, perm[self.stance_body])
                    slip = max(slip, float(np.linalg.norm((now - stance_ref)[:2])))
            # the torques, model labels -> physical joints
            u = sol[1]
            f = np.zeros(n)
            f[dom.dom.actuated] = u
            lo, hi = self.domain_bounds[k]
            bound = np.where(u >= 0, hi, -lo)
            ratio = np.abs(u) / bound
            kk = int(np.argmax(ratio))
            if ratio[kk] > peak[0]:
                # named by the physical joint (the model's label after the relabellings is perm's preimage)
                joint = self.mb.coordinates[perm[dom.dom.actuated[kk]]]
                peak = (float(ratio[kk]), joint, float(u[kk]), float(bound[kk]))
            d.ctrl[:] = (T.T @ f)[self.mm.actuated]
            if sample:
                rec_t = float(d.time)
                for key, v in (("t", rec_t), ("q", d.qpos.copy()), ("dq", d.qvel.copy()), ("ctrl", d.ctrl.copy()),
                               ("domain", k), ("step", out.steps_completed),
                               ("contact_position", d.geom_xpos[self.spheres].copy()),
                               ("contact_force", self._contact_forces(d))):
                    rec[key].append(v)
            if push_at is not None and push_left and d.time >= push_at - 1e-9:
                d.xfrc_applied[pushed, :3] = push_force
                push_left -= 1
            elif push is not None:
                d.xfrc_applied[pushed, :3] = 0.0
            t2 = time.perf_counter()
            before = d.time
            mj.mj_step(m, d, nstep=nstep)
            phys_s += time.perf_counter() - t2
            if d.time <= before:  # MuJoCo resets the state after bad accelerations
                fail("MuJoCo's integration failed (bad accelerations)")
                break
        out.simulated_s = float(d.time)
        out.wall_s = time.perf_counter() - wall0
        out.physics_s, out.controller_s = phys_s, ctrl_s
        out.qp = {name: c for name, c in controller_summary(loop).items() if c["controller"] == "qp"}
        out.arrays = {key: np.array(v) for key, v in rec.items()}
        out.arrays["coordinates"] = np.array(self.mb.coordinates)
        return out

    def _optimised_peak(self) -> float:
        """Largest |u_j| / bound_j over the optimised nodes."""
        peak = 0.0
        for d, (lo, hi) in zip(self.loop.domains, self.domain_bounds):
            u = d.nodes_u
            peak = max(peak, float((np.abs(u) / np.where(u >= 0, hi, -lo)).max()))
        return peak

    def _optimised_step(self) -> float:
        free = self.loop.free
        first = self.loop.domains[0].nodes_q[0]
        last = self.loop.domains[-1].nodes_q[-1]
        return float(np.linalg.norm(last[free] - first[free]))


def simulate_mujoco(library, system, problem, x, steps: int = 20, controller=None, epsilon=None,
                    law: dict | None = None) -> MujocoRun:
    """`steps` steps of a solved gait (its kernels `library`, system, layout and x) in MuJoCo from the optimised
    orbit's start; with `law` (the summary's `stability.event_law`) under the event-based law."""
    return MujocoWalk(system, problem, library, x, controller=controller, epsilon=epsilon, law=law).run(steps)


def describe_mujoco(r: MujocoRun) -> list:
    """Lines for the terminal."""
    opt = r.optimised
    lines = [f"MuJoCo: {r.steps_completed}/{r.steps} steps, {r.status}; controller "
             + ", ".join(f"{k} {v}" for k, v in r.controller.items())
             + (f", event-based law (largest |δα| {max(r.corrections, default=0.0):.3g})" if r.event_law else "")
             + f"; {r.simulated_s:.2f} s simulated in {r.wall_s:.2f} s "
               f"({r.wall_s / max(r.simulated_s, 1e-9):.2f} s per simulated second)"]
    lines.append(f"  optimised gait: period {opt['period_s']:.4f} s, step length {opt['step_length_m']:.4f} m")
    lines.append("  step  period (s)  length (m)  post-impact Δ  peak torque (of bound)  slip (mm)")
    for s in r.records:
        dist = "–" if s.post_impact_distance is None else f"{s.post_impact_distance:.2e}"
        lines.append(f"  {s.step:4d}  {s.period_s:10.4f}  {s.step_length_m:10.4f}  {dist:>13}  "
                     f"{100 * s.peak_torque:5.1f} % {s.peak_torque_joint:<14} {1e3 * s.slip_m:9.2f}")
    for name, q in r.qp.items():
        lines.append(f"  QP in {name}: {q['output_dynamics_held']} steps with the output dynamics held, "
                     f"{q['output_dynamics_weighted']} as an objective, {q['eq19_fallback']} by eq. (19); "
                     f"{q['ms_per_step']:.3f} ms per control step")
    return lines
