# A small two-domain cycle with every constraint family of flat-footed walking, solved end to end in the tests:
# tests/specs/robots/springfoot.urdf (planar, 11 coordinates: BasePosX, BasePosZ, BaseRotY, hip, knee, ankle
# pitch and a passive foot spring per leg). Double support -> (rear foot's force reaches 0) -> single support
# -> (plastic impact, left <-> right) -> double support.
#
# Outputs (eq. 16 with rank [B Jᵀ]): double support holds both feet flat, n_v = 6, and one of the 5 admissible
# directions (pelvis up, both springs extend) moves no actuator: rank 10, n2 = 10 - 6 - 1 = 3. Single support:
# n_v = 3, n2 = m - 1 = 5; the springs are the underactuated coordinates.
# Phase variable and y1: the linearised hip position δp_hip = -(La + Lc + Lt) θ_ankle - Lt θ_knee with
# La = 0.1 m (sole to ankle), Lc = Lt = 0.35 m.
hybridc: 1
name: springfoot

robot:
  urdf: robots/springfoot.urdf
  base: planar
  gravity: 9.81
  points:
    right_foot: {link: right_sole, offset: [0, 0, 0]}
    left_foot: {link: left_sole, offset: [0, 0, 0]}
    left_toe: {link: left_toe, offset: [0, 0, 0]}
    left_heel: {link: left_heel, offset: [0, 0, 0]}
  springs:
    - {joint: right_spring, stiffness: 20000.0, damping: 200.0, rest: 0.0}
    - {joint: left_spring, stiffness: 20000.0, damping: 200.0, rest: 0.0}

phase_variables:
  step:
    linear: {right_ankle: -0.8, right_knee: -0.35}
    direction: increasing

x-actuated: &actuated [right_hip, right_knee, right_ankle, left_hip, left_knee, left_ankle]
x-stance-foot: &stance_foot
  {name: stance_foot, point: right_foot, type: planar, friction: 0.6, friction_model: cone,
   zmp: {x: [-0.06, 0.12], y: [-0.05, 0.05]}}
x-hip-velocity: &hip_velocity {name: hip_velocity, linear: {right_ankle: -0.8, right_knee: -0.35}}
x-common-outputs:
  - &stance_knee {name: stance_knee, linear: {right_knee: 1.0}}
  - &stance_torso {name: stance_torso_pitch, linear: {right_ankle: -1.0, right_knee: -1.0, right_hip: -1.0}}
  - &swing_knee {name: swing_knee, linear: {left_knee: 1.0}}

domains:
  double_support:
    cardinal_nodes: 3
    actuated: *actuated
    contacts:
      - *stance_foot
      - {name: swing_foot, point: left_foot, type: planar, friction: 0.6, friction_model: pyramid,
         zmp: {x: [-0.06, 0.12], y: [-0.05, 0.05]}}
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 4
      velocity: *hip_velocity
      position: [*stance_knee, *stance_torso, *swing_knee]
  single_support:
    cardinal_nodes: 5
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
        - *stance_knee
        - *stance_torso
        - *swing_knee
        - {name: swing_slope, linear: {right_ankle: -1.0, right_knee: -1.0, right_hip: -1.0, left_hip: 1.0,
                                       left_knee: 0.5}}
        - {name: swing_foot_pitch, linear: {left_toe.z: 1.0, left_heel.z: -1.0}}   # frame positions

edges:
  - name: lift_off
    source: double_support
    target: single_support
    guard: {contact: swing_foot, direction: falling}
    reset: {impact: none}
  - name: strike
    source: single_support
    target: double_support
    guard: {point: left_foot, axis: z, direction: falling, min_speed: 0.0}
    reset:
      impact: plastic
      relabel:
        swap: [[left_hip, right_hip], [left_knee, right_knee], [left_ankle, right_ankle],
               [left_spring, right_spring]]
      free: [BasePosX]

cost:
  - {type: cost_of_transport, weight: 1.0, distance: BasePosX, smoothing: 0.01}

constraints:
  - {type: orientation, link: torso, min: [-.inf, -0.1, -.inf], max: [.inf, 0.2, .inf]}
  - {type: point_velocity, point: left_foot, domains: [single_support], nodes: last,
     min: [-0.1, -.inf, -0.3], max: [0.3, .inf, 0.0]}
  - {type: output, output: swing_slope, domains: [single_support], min: -0.5, max: 0.5}

bounds:
  torque: {all: [-150, 150]}
  duration: {double_support: [0.04, 0.3], single_support: [0.2, 0.6]}
  coordinates:
    BasePosX: [-0.5, 1.0]
    BasePosZ: [0.6, 0.85]
    BaseRotY: [-0.4, 0.4]
    right_knee: [0.0, 1.5]
    left_knee: [0.0, 1.5]
  velocities: {all: [-10, 10]}
  desired_velocity: [0.2, 0.6]
  alpha:
    swing_foot_pitch: [0, 0]

solver:
  max_iter: 1000
  tol: 1.0e-6
  constr_viol_tol: 1.0e-8
  hessian: exact

initial_guess:
  type: random
  seed: 1
  noise: 0.2
  posture: {BasePosZ: 0.78, right_knee: 0.3, left_knee: 0.3, right_hip: -0.15, left_hip: -0.15,
            right_ankle: -0.15, left_ankle: -0.15}

verify_tolerance: 1.0e-6
