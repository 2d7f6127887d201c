# DURUS with arms, the arms held by one posture output (fixed α): the variant of bench/specs/durus_arms.yaml that
# does not solve. With every arm coefficient fixed the arms are locked to the torso, and the post-impact condition
# ẏ2+ = 0 at the strike asks the impact (which gives the arms no impulse) to leave the torso's twist unchanged:
# eight rows on six components, two of them dependent (singular values 5e-12 and 2.5e-8 on 3 + 4 cardinal
# nodes); IPOPT took 40-110 s per iteration (bench/README.md, "DURUS with arms"). Kept for that measurement.
#
# Model: bench/robots/durus_arms.urdf (written by bench/robots/make_durus_arms.py): specs/robots/durus.urdf's
# legs, foot springs, waist and torso unchanged, and two arms of four joints each on the torso (shoulder pitch,
# roll, yaw, elbow pitch), 89.9 kg. n = 31: the floating base, 15 leg and waist joints, 2 foot springs, 8 arm
# joints; m = 23 actuators.
#
# Everything but the arms is specs/durus_flat.yaml (its header explains the outputs, phase variable and
# constraints). The arms are held by one posture output (`arms`, declared once at the top level and used by both
# domains): eight outputs y = q_joint whose Bézier coefficients are all fixed at the posture's values, so the arms
# add 8 outputs to each domain (eq. 16: 9 + 8 = 17 in double support, 14 + 8 = 22 in single support) and no free
# coefficient. The posture is mirror-symmetric (left roll = - right roll), as the relabelling at the strike needs:
# the fixed values after the reset are the mirrored ones before it.
#
# The start (`initial_guess.posture`) gives every coordinate whose bounds are not symmetric about the posture a
# value: the ankle rolls (the middle of their bounds is ±0.26 rad, 15° of foot roll) and every arm joint (the middle of the shoulder roll's bounds is ±0.61
# rad, and of the elbow's -1.18 rad).
#
# NLP size (`hybridc check bench/specs/durus_arms_posture.yaml`): 7422 variables, 8229 constraints, 154821
# Jacobian non-zeros.
hybridc: 1
name: durus_arms_posture

robot:
  urdf: ../robots/durus_arms.urdf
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

phase_variables:
  step:
    linear: {RightAnklePitch: -0.9295, RightKneePitch: -0.37}   # δp_hip
    direction: increasing

x-actuated: &actuated [WaistYaw, WaistRoll, WaistPitch,
                       RightHipYaw, RightHipRoll, RightHipPitch, RightKneePitch, RightAnklePitch, RightAnkleRoll,
                       LeftHipYaw, LeftHipRoll, LeftHipPitch, LeftKneePitch, LeftAnklePitch, LeftAnkleRoll,
                       LeftShoulderPitch, LeftShoulderRoll, LeftShoulderYaw, LeftElbowPitch,
                       RightShoulderPitch, RightShoulderRoll, RightShoulderYaw, RightElbowPitch]

x-stance-foot: &stance_foot
  {name: stance_foot, point: right_foot, type: planar, friction: 0.5, friction_model: cone,
   torsional_friction: 0.1, zmp: {x: [-0.1, 0.2], y: [-0.2, 0.1]}}

# outputs declared once: the upper body and the stance leg, used by both domains (eq. 39 ties their α across
# lift-off); the arms are a posture
outputs:
  hip_velocity: {linear: {RightAnklePitch: -0.9295, RightKneePitch: -0.37}}   # y1 = d/dt δp_hip - v_d
  stance_knee: {linear: {RightKneePitch: 1.0}}
  stance_torso_pitch: {linear: {RightAnklePitch: -1.0, RightKneePitch: -1.0, RightHipPitch: -1.0}}
  stance_ankle_roll: {linear: {RightAnkleRoll: 1.0}}
  stance_torso_roll: {linear: {RightAnkleRoll: -1.0, RightHipRoll: -1.0}}
  stance_hip_yaw: {linear: {RightHipYaw: 1.0}}
  waist_roll: {linear: {WaistRoll: 1.0}}
  waist_pitch: {linear: {WaistPitch: 1.0}}
  waist_yaw: {linear: {WaistYaw: 1.0}}
  swing_knee: {linear: {LeftKneePitch: 1.0}}
  arms:   # held still, slightly out to the side, elbows a little bent; mirror-symmetric
    posture: {LeftShoulderPitch: 0.0, LeftShoulderRoll: 0.1, LeftShoulderYaw: 0.0, LeftElbowPitch: -0.3,
              RightShoulderPitch: 0.0, RightShoulderRoll: -0.1, RightShoulderYaw: 0.0, RightElbowPitch: -0.3}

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
      velocity: hip_velocity
      position: [stance_knee, stance_torso_pitch, stance_ankle_roll, stance_torso_roll, stance_hip_yaw,
                 waist_roll, waist_pitch, waist_yaw, swing_knee, arms]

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
      velocity: hip_velocity
      position:
        - stance_knee
        - stance_torso_pitch
        - stance_ankle_roll
        - stance_torso_roll
        - stance_hip_yaw
        - waist_roll
        - waist_pitch
        - waist_yaw
        - swing_knee
        - arms
        # nonstance slope: pelvis pitch + swing hip pitch + Lc/(Lc + Lt) swing knee
        - {name: swing_slope, linear: {RightAnklePitch: -1.0, RightKneePitch: -1.0, RightHipPitch: -1.0,
                                       LeftHipPitch: 1.0, LeftKneePitch: 0.4789}}
        - {name: swing_leg_roll, linear: {RightHipRoll: 1.0, LeftHipRoll: -1.0}}   # leg separation
        - {name: swing_foot_roll, linear: {left_sole_out.z: 1.0, left_sole_in.z: -1.0}}
        - {name: swing_foot_pitch, linear: {left_toe.z: 1.0, left_heel.z: -1.0}}
        - {name: swing_foot_yaw, linear: {left_toe.y: 1.0, left_heel.y: -1.0}}

edges:
  - name: lift_off
    source: double_support
    target: single_support
    guard: {contact: swing_foot, direction: falling}   # the rear foot's normal force reaches 0 (eq. 46)
    reset: {impact: none}
  - name: strike
    source: single_support
    target: double_support
    guard: {point: left_foot, axis: z, direction: falling, min_speed: 0.0}   # eq. (47)
    reset:
      impact: plastic
      relabel:   # left <-> right (legs and arms), and the mirror y -> -y flips rolls, yaws and BasePosY
        swap: [[LeftHipYaw, RightHipYaw], [LeftHipRoll, RightHipRoll], [LeftHipPitch, RightHipPitch],
               [LeftKneePitch, RightKneePitch], [LeftAnklePitch, RightAnklePitch],
               [LeftAnkleRoll, RightAnkleRoll], [LeftFootSpring, RightFootSpring],
               [LeftShoulderPitch, RightShoulderPitch], [LeftShoulderRoll, RightShoulderRoll],
               [LeftShoulderYaw, RightShoulderYaw], [LeftElbowPitch, RightElbowPitch]]
        negate: [BasePosY, BaseRotZ, BaseRotX, WaistYaw, WaistRoll, LeftHipYaw, RightHipYaw, LeftHipRoll,
                 RightHipRoll, LeftAnkleRoll, RightAnkleRoll, LeftShoulderRoll, RightShoulderRoll,
                 LeftShoulderYaw, RightShoulderYaw]
      free: [BasePosX]

cost:
  - {type: cost_of_transport, weight: 1.0, distance: BasePosX, smoothing: 0.01}   # eq. (49)

constraints:   # Table I
  - {type: orientation, link: WaistPitchLink, min: [-0.2, -0.1, -0.1], max: [0.2, 0.4, 0.1]}     # eq. (50)
  - {type: point_velocity, point: left_foot, domains: [single_support], nodes: last,
     min: [-0.1, -0.1, -0.25], max: [0.3, 0.1, 0.0]}                                              # eq. (51)
  - {type: output, output: swing_leg_roll, domains: [single_support], min: -0.1, max: 0.0}      # eq. (52)

bounds:
  torque:
    all: [-400, 400]
    LeftShoulderPitch: [-150, 150]
    RightShoulderPitch: [-150, 150]
    LeftShoulderRoll: [-150, 150]
    RightShoulderRoll: [-150, 150]
    LeftShoulderYaw: [-80, 80]
    RightShoulderYaw: [-80, 80]
    LeftElbowPitch: [-80, 80]
    RightElbowPitch: [-80, 80]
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
  max_iter: 4000
  tol: 1.0e-6
  constr_viol_tol: 1.0e-8
  linear_solver: mumps
  hessian: exact

# A seeded random start: the nominal walking ramp with node-by-node noise at 0.2 of the default amplitudes. The
# posture gives the ankle rolls and the arm joints their values (see the header).
initial_guess:
  type: random
  seed: 1
  noise: 0.2
  posture: {BasePosZ: 0.93, RightKneePitch: 0.3, LeftKneePitch: 0.3, RightHipPitch: -0.15,
            LeftHipPitch: -0.15, RightAnklePitch: -0.15, LeftAnklePitch: -0.15, BasePosY: 0.1,
            RightHipRoll: 0.0, LeftHipRoll: 0.0, RightAnkleRoll: 0.0, LeftAnkleRoll: 0.0,
            LeftShoulderPitch: 0.0, LeftShoulderRoll: 0.1, LeftShoulderYaw: 0.0, LeftElbowPitch: -0.3,
            RightShoulderPitch: 0.0, RightShoulderRoll: -0.1, RightShoulderYaw: 0.0, RightElbowPitch: -0.3}

verify_tolerance: 1.0e-6

domain_parameters: per_domain
