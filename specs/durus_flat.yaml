# DURUS: 3-D flat-footed walking (paper Sec. V-B): double support -> single support -> (impact, relabel) -> ...
#
# Model: specs/robots/durus.urdf, 23 coordinates: floating base (BasePosX/Y/Z, Z-Y-X Euler angles
# BaseRotZ/Y/X, smooth over a walking gait since the pelvis never pitches or rolls near ±90°), 15 actuated
# joints and two passive foot springs. The right leg is the stance leg; left and right are relabelled at impact.
#
# Counting outputs with eq. (16), n = 23, m = 15, one velocity output (n1 = 1):
#   double support: both feet flat, n_v = 6 + 6 = 12, n - n_v = 11 < m, so eq. (16) would ask for 10 position
#     outputs. But one of the 11 admissible directions of motion is passive: raising the pelvis while both foot
#     springs extend keeps the feet in place and moves no actuated joint (rank [B Jᵀ] = 22, not 23). That spring
#     mode is the domain's zero dynamics, so 11 - 1 - 1 = 9 position outputs: the paper's 9 (an output on a
#     spring would make one equation of motion hold twice, and the NLP's constraint Jacobian singular up to
#     collocation error). No further holonomic constraint is needed. The published DURUS scripts also hold the
#     pelvis yaw BaseRotZ; that cannot be combined with the paper's outputs: with the stance foot flat, the pelvis
#     orientation is a function of the stance hip yaw, the torso pitch, the ankle roll and the torso roll alone,
#     so holding its yaw makes those four outputs dependent, and its multiplier would be an external yaw moment.
#   single support: the stance foot flat, n_v = 6, n - n_v = 17 > m, n2 = 15 - 1 = 14 (the paper's 14); the two
#     springs are the underactuated coordinates (rank [B Jᵀ] = 21 = m + n_v, as eq. (16) assumes).
#
# Angle conventions (see the URDF header): pitch about +y, knee flexion positive, hip pitch positive = thigh
# backward, ankle pitch positive = toe down; roll about +x for both legs (not mirrored), yaw about +z.
# With the stance foot flat, the pelvis pitch is -(ankle + knee + hip pitch) and the hip moves forward by
# δp_hip = -(La + Lc + Lt) θ_ankle - Lt θ_knee (linearised, eq. 48 in this model's conventions) with
# La = 0.2195 m (sole to ankle), Lc = 0.34 m (calf), Lt = 0.37 m (thigh).
#
# NLP size (`hybridc check specs/durus_flat.yaml`): 5486 variables, 6325 constraints, 111837 Jacobian
# non-zeros, density 0.322 %, because this spec keeps one block of domain parameters P = (T, α, θ±, v_d, d) per
# domain (`domain_parameters: per_domain`, at the end). With the paper's layout, `domain_parameters: per_node`
# (P copied at every node and tied, eqs. 44-45): 9236 variables, 10075 constraints, 119347 non-zeros, density
# 0.128 %; the paper reports 8974, 9893 and 0.13 %. Against the paper, the differences come from what is copied
# besides T and α: θ± of the phase variable, the desired velocity v_d and the distance d of the cost of
# transport (+4 per node), the impulse δF and η̄ of both domains (but the feet's heights, which the ground holds)
# are variables, and the path constraints of
# Table I add rows at every node (torso orientation: 3 inequality rows per node). Both layouts are the same
# gait problem; with one block per domain IPOPT's iterations cost about half as much here and, over random
# seeds 1-10, fewer were needed (bench/README.md).
#
# Assumptions (values not published): foot spring stiffness 50 kN/m and damping 400 N s/m, which give a
# static deflection of 1.6 cm under the robot's weight (788 N) in single support, inside the joint range
# -0.01 ... 0.05 m.
hybridc: 1
name: durus_flat

robot:
  urdf: robots/durus.urdf
  base: floating
  gravity: 9.81
  points:
    right_foot: {link: RightFootContact, offset: [0, 0, 0]}   # contact point under the ankle, normal +z
    left_foot: {link: LeftFootContact, offset: [0, 0, 0]}
    left_toe: {link: LeftToe, offset: [0, 0, 0]}              # 0.2 m ahead of the contact point
    left_heel: {link: LeftHeel, offset: [0, 0, 0]}            # 0.1 m behind it
    left_sole_in: {link: LeftFootContact, offset: [0, -0.1, 0]}
    left_sole_out: {link: LeftFootContact, offset: [0, 0.1, 0]}
  springs:
    - {joint: RightFootSpring, stiffness: 50000.0, damping: 400.0, rest: 0.0}
    - {joint: LeftFootSpring, stiffness: 50000.0, damping: 400.0, rest: 0.0}

# One phase variable for the whole step: τ runs 0 -> 1 from the start of double support to the impact, so the
# outputs shared by both domains follow one Bézier polynomial each (eq. 39).
phase_variables:
  step:
    linear: {RightAnklePitch: -0.9295, RightKneePitch: -0.37}   # δp_hip
    direction: increasing

x-actuated: &actuated [WaistYaw, WaistRoll, WaistPitch,
                       RightHipYaw, RightHipRoll, RightHipPitch, RightKneePitch, RightAnklePitch, RightAnkleRoll,
                       LeftHipYaw, LeftHipRoll, LeftHipPitch, LeftKneePitch, LeftAnklePitch, LeftAnkleRoll]

x-stance-foot: &stance_foot
  # flat foot (Example 2): holds position and orientation, wrench (f, m) at the contact point; μ = 0.5;
  # the centre of pressure stays on the sole: 0.2 m to the toe, 0.1 m to the heel, 0.1 m to the inner and
  # 0.2 m to the outer edge (the published DURUS contact geometry)
  {name: stance_foot, point: right_foot, type: planar, friction: 0.5, friction_model: cone,
   torsional_friction: 0.1, zmp: {x: [-0.1, 0.2], y: [-0.2, 0.1]}}

x-hip-velocity: &hip_velocity
  {name: hip_velocity, linear: {RightAnklePitch: -0.9295, RightKneePitch: -0.37}}   # y1 = d/dt δp_hip - v_d

domains:
  double_support:
    cardinal_nodes: 10
    actuated: *actuated
    contacts:
      - *stance_foot
      - {name: swing_foot, point: left_foot, type: planar, friction: 0.5, friction_model: cone,
         torsional_friction: 0.1, zmp: {x: [-0.1, 0.2], y: [-0.1, 0.2]}}
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 4
      velocity: *hip_velocity
      position:
        - {name: stance_knee, linear: {RightKneePitch: 1.0}}
        - {name: stance_torso_pitch, linear: {RightAnklePitch: -1.0, RightKneePitch: -1.0, RightHipPitch: -1.0}}
        - {name: stance_ankle_roll, linear: {RightAnkleRoll: 1.0}}
        - {name: stance_torso_roll, linear: {RightAnkleRoll: -1.0, RightHipRoll: -1.0}}
        - {name: stance_hip_yaw, linear: {RightHipYaw: 1.0}}
        - {name: waist_roll, linear: {WaistRoll: 1.0}}
        - {name: waist_pitch, linear: {WaistPitch: 1.0}}
        - {name: waist_yaw, linear: {WaistYaw: 1.0}}
        - {name: swing_knee, linear: {LeftKneePitch: 1.0}}

  single_support:
    cardinal_nodes: 20
    actuated: *actuated
    contacts:
      - *stance_foot
    unilateral:
      - {name: swing_toe_height, point: left_toe, axis: z, min: 0.0}
      - {name: swing_heel_height, point: left_heel, axis: z, min: 0.0}
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 4
      velocity: *hip_velocity
      position:
        - {name: stance_knee, linear: {RightKneePitch: 1.0}}
        - {name: stance_torso_pitch, linear: {RightAnklePitch: -1.0, RightKneePitch: -1.0, RightHipPitch: -1.0}}
        - {name: stance_ankle_roll, linear: {RightAnkleRoll: 1.0}}
        - {name: stance_torso_roll, linear: {RightAnkleRoll: -1.0, RightHipRoll: -1.0}}
        - {name: stance_hip_yaw, linear: {RightHipYaw: 1.0}}
        - {name: waist_roll, linear: {WaistRoll: 1.0}}
        - {name: waist_pitch, linear: {WaistPitch: 1.0}}
        - {name: waist_yaw, linear: {WaistYaw: 1.0}}
        - {name: swing_knee, linear: {LeftKneePitch: 1.0}}
        # nonstance slope: pelvis pitch + swing hip pitch + Lc/(Lc + Lt) swing knee
        - {name: swing_slope, linear: {RightAnklePitch: -1.0, RightKneePitch: -1.0, RightHipPitch: -1.0,
                                       LeftHipPitch: 1.0, LeftKneePitch: 0.4789}}
        - {name: swing_leg_roll, linear: {RightHipRoll: 1.0, LeftHipRoll: -1.0}}   # leg separation
        # the swing foot's orientation through heights and a lateral offset of its points (no inverse trig)
        - {name: swing_foot_roll, linear: {left_sole_out.z: 1.0, left_sole_in.z: -1.0}}
        - {name: swing_foot_pitch, linear: {left_toe.z: 1.0, left_heel.z: -1.0}}
        - {name: swing_foot_yaw, linear: {left_toe.y: 1.0, left_heel.y: -1.0}}

edges:
  - name: lift_off
    source: double_support
    target: single_support
    guard: {contact: swing_foot, direction: falling}   # the rear foot's normal force reaches 0 (eq. 46)
    reset: {impact: none}                              # nothing jumps
  - name: strike
    source: single_support
    target: double_support
    guard: {point: left_foot, axis: z, direction: falling, min_speed: 0.0}   # eq. (47)
    reset:
      impact: plastic
      relabel:   # left <-> right, and the mirror y -> -y flips roll, yaw and the lateral base position
        swap: [[LeftHipYaw, RightHipYaw], [LeftHipRoll, RightHipRoll], [LeftHipPitch, RightHipPitch],
               [LeftKneePitch, RightKneePitch], [LeftAnklePitch, RightAnklePitch],
               [LeftAnkleRoll, RightAnkleRoll], [LeftFootSpring, RightFootSpring]]
        negate: [BasePosY, BaseRotZ, BaseRotX, WaistYaw, WaistRoll, LeftHipYaw, RightHipYaw, LeftHipRoll,
                 RightHipRoll, LeftAnkleRoll, RightAnkleRoll]
      free: [BasePosX]

cost:
  - {type: cost_of_transport, weight: 1.0, distance: BasePosX, smoothing: 0.01}   # eq. (49)

constraints:   # Table I
  - {type: orientation, link: WaistPitchLink, min: [-0.2, -0.1, -0.1], max: [0.2, 0.4, 0.1]}     # eq. (50)
  - {type: point_velocity, point: left_foot, domains: [single_support], nodes: last,
     min: [-0.1, -0.1, -0.25], max: [0.3, 0.1, 0.0]}                                              # eq. (51)
  - {type: output, output: swing_leg_roll, domains: [single_support], min: -0.1, max: 0.0}      # eq. (52)

bounds:
  torque: {all: [-400, 400]}
  duration: {double_support: [0.04, 0.3], single_support: [0.2, 0.6]}
  coordinates:
    BasePosX: [-0.5, 1.0]
    BasePosY: [-0.3, 0.3]
    BasePosZ: [0.7, 1.0]
    BaseRotZ: [-0.2, 0.2]
    BaseRotY: [-0.4, 0.4]
    BaseRotX: [-0.3, 0.3]
    RightKneePitch: [0.0, 1.5]
    LeftKneePitch: [0.0, 1.5]
  velocities: {all: [-10, 10]}
  desired_velocity: [0.1, 0.6]
  alpha:   # the swing foot stays flat and points forward: desired values 0
    swing_foot_roll: [0, 0]
    swing_foot_pitch: [0, 0]
    swing_foot_yaw: [0, 0]

solver:
  max_iter: 4000   # over random seeds 1-10 the slowest converged in 3134 iterations (bench/README.md)
  tol: 1.0e-6
  constr_viol_tol: 1.0e-8
  linear_solver: mumps
  hessian: exact
  # the runner's Hessian shift (docs/spec.md): from the seeded start 736 iterations instead of 2758, 1.22
  # factorisations of the KKT matrix per iteration instead of 2.17 (bench/README.md, "The Hessian shift")
  hessian_shift: 0.7

# A seeded random start (Table II): the nominal walking ramp (balanced contact forces, springs and torques) with
# node-by-node noise at 0.2 of the default amplitudes.
initial_guess:
  type: random
  seed: 1
  noise: 0.2
  posture: {BasePosZ: 0.93, RightKneePitch: 0.3, LeftKneePitch: 0.3, RightHipPitch: -0.15,
            LeftHipPitch: -0.15, RightAnklePitch: -0.15, LeftAnklePitch: -0.15, BasePosY: 0.1,
            RightHipRoll: 0.0, LeftHipRoll: 0.0}

verify_tolerance: 1.0e-6

# one P per domain instead of the paper's per-node copies (see the header)
domain_parameters: per_domain
