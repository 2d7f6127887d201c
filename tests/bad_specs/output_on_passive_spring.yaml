# expect: output_on_passive_spring.yaml:51: domains.double_support.outputs: domain 'double_support' has 10 position outputs but eq. (16) requires 9 (of the n - n_v = 23 - 12 admissible directions of motion 1 is driven by no actuator (rank [B Jᵀ] = 22: a passive coordinate such as a spring, left to the zero dynamics), so 10 outputs in all, 1 velocity outputs); 'swing_spring' moves the passive direction, so it is the output to drop
# an output on the rear foot's spring in double support, where the spring mode is passive (eq. 16 counts 10)
hybridc: 1
name: durus_flat

robot:
  urdf: ../../specs/robots/durus.urdf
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
        - {name: swing_spring, linear: {LeftFootSpring: 1.0}}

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
  max_iter: 3000
  tol: 1.0e-6
  constr_viol_tol: 1.0e-8
  linear_solver: mumps
  hessian: exact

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
