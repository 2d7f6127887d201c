"""specs/robots/durus.urdf: the DURUS humanoid in world-aligned link frames.

The model is checked against the published FROST DURUS URDF it is derived from: same mass, same mass matrix,
same nonlinear effects and same link and foot-point positions for random configurations, once the coordinates
whose sign was flipped are mapped (q_ref = S q, S diagonal +-1; no coordinate is flipped in this model).
"""
from __future__ import annotations

import os
import re

import numpy as np
import pinocchio as pin
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DURUS = os.path.join(ROOT, "specs", "robots", "durus.urdf")
REFERENCE_CANDIDATES = [
    os.path.normpath(os.path.join(ROOT, "..", "shared", "reference", "durus_model.urdf")),
    "/work/shared/reference/durus_model.urdf",
]

TOTAL_MASS = 80.29545
JOINTS = ["LeftHipYaw", "LeftHipRoll", "LeftHipPitch", "LeftKneePitch", "LeftAnklePitch", "LeftAnkleRoll",
          "LeftFootSpring", "RightHipYaw", "RightHipRoll", "RightHipPitch", "RightKneePitch", "RightAnklePitch",
          "RightAnkleRoll", "RightFootSpring", "WaistYaw", "WaistRoll", "WaistPitch"]
# Joints whose coordinate has the opposite sign to the reference's (q_ref = -q): none.
FLIPPED: tuple = ()

# Foot points of the model: (reference parent link, offset in the reference link frame).
# Contact (0.07149, 0, 0), normal -x; the rolling-edge distances of the FROST DURUS script are about the link's
# y axis (= world +x at q = 0) 0.1 / 0.2 and about its z axis (= world -y) 0.2 / 0.1.
C = 0.07149
FOOT_POINTS = {}
for _side in ("Left", "Right"):
    _link = _side + "FootSpringLink"
    FOOT_POINTS[_side + "FootContact"] = (_link, (C, 0.0, 0.0))
    FOOT_POINTS[_side + "Toe"] = (_link, (C, 0.2, 0.0))
    FOOT_POINTS[_side + "Heel"] = (_link, (C, -0.1, 0.0))
    # +y-world edge (-z of the reference frame) 0.1, -y-world edge (+z) 0.2, for both feet
    FOOT_POINTS[_side + ("SoleOuter" if _side == "Left" else "SoleInner")] = (_link, (C, 0.0, -0.1))
    FOOT_POINTS[_side + ("SoleInner" if _side == "Left" else "SoleOuter")] = (_link, (C, 0.0, 0.2))


def _reference_path():
    for path in REFERENCE_CANDIDATES:
        if os.path.isfile(path):
            return path
    pytest.skip("reference DURUS URDF (FROST) not available")


def _snap_rpy(text: str) -> str:
    """The reference writes pi/2 to 11 decimals in its rpy attributes; make those exact multiples of pi/2."""
    def snap(match):
        out = []
        for v in match.group(1).split():
            k = round(float(v) / (np.pi / 2))
            assert abs(float(v) - k * np.pi / 2) < 1e-9, v
            out.append(repr(k * np.pi / 2))
        return 'rpy="%s"' % " ".join(out)
    return re.sub(r'rpy="([^"]*)"', snap, text)


@pytest.fixture(scope="module")
def model():
    return pin.buildModelFromUrdf(DURUS, pin.JointModelFreeFlyer())


@pytest.fixture(scope="module", params=["exact-rpy", "as-published"])
def reference(request):
    """The reference model; 'exact-rpy' with its quarter-turn rotations made exact, 'as-published' unchanged."""
    path = _reference_path()
    if request.param == "as-published":
        return request.param, pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    with open(path) as fh:
        text = _snap_rpy(fh.read())
    return request.param, pin.buildModelFromXML(text, pin.JointModelFreeFlyer())


def _body(model, name):
    return model.getFrameId(name, pin.FrameType.BODY)


def test_structure_and_axes(model):
    assert model.nq == 24 and model.nv == 23  # free-flyer (7 q with the quaternion, 6 v) + 17 joints
    assert [model.names[i] for i in range(2, model.njoints)] == JOINTS
    assert abs(sum(model.inertias[i].mass for i in range(model.njoints)) - TOTAL_MASS) < 1e-9
    expected = {"Yaw": "JointModelRZ", "Roll": "JointModelRX", "Pitch": "JointModelRY", "Spring": "JointModelPZ"}
    for i in range(2, model.njoints):
        kind = next(k for k in expected if model.names[i].endswith(k))
        assert model.joints[i].shortname() == expected[kind], model.names[i]
    knee = model.joints[model.getJointId("LeftKneePitch")].idx_q
    assert model.lowerPositionLimit[knee] == 0.0 and model.upperPositionLimit[knee] > 3.1  # flexion positive


def test_hybridc_loader():
    from hybridc.model.multibody import load_multibody

    mb = load_multibody(DURUS, "floating")
    assert mb.n == 23
    assert mb.coordinates == ["BasePosX", "BasePosY", "BasePosZ", "BaseRotZ", "BaseRotY", "BaseRotX"] + JOINTS
    assert abs(mb.total_mass - TOTAL_MASS) < 1e-9
    for name in FOOT_POINTS:
        assert name in mb.links


def test_mass_matches_reference(model):
    ref = pin.buildModelFromUrdf(_reference_path(), pin.JointModelFreeFlyer())
    mass = lambda m: sum(m.inertias[i].mass for i in range(m.njoints))
    assert abs(mass(model) - mass(ref)) < 1e-9


def test_zero_configuration(model):
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    for frame in model.frames:
        R = data.oMf[model.getFrameId(frame.name, frame.type)].rotation
        assert np.array_equal(R, np.eye(3)), frame.name  # every frame world-aligned, exactly
    pos = {f.name: data.oMf[_body(model, f.name)].translation.copy()
           for f in model.frames if f.type == pin.FrameType.BODY}
    left, right = pos["LeftFootContact"], pos["RightFootContact"]
    assert abs(left[2] - right[2]) < 1e-12
    assert all(p[2] >= left[2] - 1e-12 for p in pos.values())  # the lowest points (the sole plane)
    np.testing.assert_allclose(left, right * [1, -1, 1], atol=1e-12)  # mirror images
    assert left[1] > 0 > right[1]
    np.testing.assert_allclose(left, [0.0, 0.1078, -0.97449], atol=1e-12)
    for side in ("Left", "Right"):
        c = pos[side + "FootContact"]
        for point in ("Toe", "Heel", "SoleInner", "SoleOuter"):
            assert abs(pos[side + point][2] - c[2]) < 1e-12
        assert pos[side + "Toe"][0] - c[0] == pytest.approx(0.2) and c[0] - pos[side + "Heel"][0] == pytest.approx(0.1)
        inner, outer = pos[side + "SoleInner"][1], pos[side + "SoleOuter"][1]
        assert (inner > outer) if side == "Right" else (inner < outer)  # inner edge toward the mid-plane


def _random_q(model, rng):
    q = pin.neutral(model)
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    q[7:] = rng.uniform(lo, hi)
    return q


def test_dynamics_match_reference(model, reference):
    kind, ref = reference
    assert ref.nq == model.nq and ref.nv == model.nv
    # index maps and signs: q_ref = S q_new (the free-flyer coordinates are the same in both)
    iq, iv = np.arange(model.nq), np.arange(model.nv)
    sq, sv = np.ones(model.nq), np.ones(model.nv)
    for name in JOINTS:
        jn, jr = model.joints[model.getJointId(name)], ref.joints[ref.getJointId(name)]
        iq[jn.idx_q], iv[jn.idx_v] = jr.idx_q, jr.idx_v
        sq[jn.idx_q] = sv[jn.idx_v] = -1.0 if name in FLIPPED else 1.0
    S = np.diag(sv)

    dn, dr = model.createData(), ref.createData()
    pin.framesForwardKinematics(ref, dr, pin.neutral(ref))
    bodies = [f.name for f in ref.frames if f.type == pin.FrameType.BODY]
    R0 = {b: dr.oMf[_body(ref, b)].rotation.copy() for b in bodies}  # reference link frames at q = 0
    for side in ("Left", "Right"):  # the contact normal, the reference link's -x axis, is world +z at q = 0
        assert np.abs(R0[side + "FootSpringLink"] @ [-1.0, 0.0, 0.0] - [0.0, 0.0, 1.0]).max() < 1e-10

    rng = np.random.default_rng(20240611)
    for _ in range(20):
        q, v = _random_q(model, rng), rng.normal(size=model.nv)
        q_ref, v_ref = np.empty(ref.nq), np.empty(ref.nv)
        q_ref[iq], v_ref[iv] = sq * q, sv * v

        M = pin.crba(model, dn, q)
        M_ref = pin.crba(ref, dr, q_ref)
        M, M_ref = np.triu(M) + np.triu(M, 1).T, np.triu(M_ref) + np.triu(M_ref, 1).T
        P = np.eye(model.nv)[iv]  # reorders the reference's velocity indices into ours
        M_ref_mapped = S @ P @ M_ref @ P.T @ S
        nle = pin.nonLinearEffects(model, dn, q, v)
        nle_ref_mapped = S @ P @ pin.nonLinearEffects(ref, dr, q_ref, v_ref)
        # 'as-published': the reference's pi/2 written to 11 decimals perturbs it at 1e-11 rad, so its
        # dynamics are compared relative to their magnitude
        m_scale = 1.0 if kind == "exact-rpy" else max(1.0, np.abs(M_ref).max())
        n_scale = 1.0 if kind == "exact-rpy" else max(1.0, np.abs(nle_ref_mapped).max())
        assert np.abs(M - M_ref_mapped).max() < 1e-10 * m_scale
        assert np.abs(nle - nle_ref_mapped).max() < 1e-10 * n_scale

        pin.framesForwardKinematics(model, dn, q)
        pin.framesForwardKinematics(ref, dr, q_ref)
        for b in bodies:
            new_pose, ref_pose = dn.oMf[_body(model, b)], dr.oMf[_body(ref, b)]
            assert np.abs(new_pose.translation - ref_pose.translation).max() < 1e-10, b
            assert np.abs(new_pose.rotation - ref_pose.rotation @ R0[b].T).max() < 1e-10, b
        for name, (link, offset) in FOOT_POINTS.items():
            expected = dr.oMf[_body(ref, link)].act(np.array(offset))
            assert np.abs(dn.oMf[_body(model, name)].translation - expected).max() < 1e-10, name
