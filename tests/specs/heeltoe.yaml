# A small four-domain heel-toe cycle (Sec. V-C in the sagittal plane), solved end to end in the tests:
# tests/specs/robots/springfoot.urdf (planar, 11 coordinates). Right is the stance leg.
#   toe_strike  (stance foot flat, swing toe on the ground)
#   -> (the swing toe's normal force reaches 0)          toe_lift   (stance foot flat)
#   -> (the stance heel's share of the sole's force 0)   heel_lift  (stance foot on its toe)
#   -> (swing heel strikes: plastic impact)              heel_strike (stance toe, swing heel)
#   -> (swing toe strikes: plastic impact, left <-> right) toe_strike
#
# Outputs (eq. 16 with rank [B Jᵀ], n = 11, m = 6):
#   toe_strike: n_v = 3 + 2, and at the nominal posture (feet level, legs alike) raising the hip while both
#     springs extend is passive: rank 10, n2 = 10 - 5 - 1 = 4.
#   toe_lift: n_v = 3, the swing spring passive: rank 10, n2 = 10 - 3 - 1 = 6 - 1 = 5.
#   heel_lift: n_v = 2, no velocity output: rank 10, n2 = 10 - 2 = 8 - ... = 5 (the foot pivots on its toe).
#   heel_strike: n_v = 2 + 2: rank 9, n2 = 9 - 4 = 5.
# Phase variable: the hip's forward position relative to the stance toe, hip.x - right_toe.x, exact for a flat
# and for a pivoting stance foot (the toe is held in both), one τ over the whole step.
hybridc: 1
name: heeltoe

robot:
  urdf: robots/springfoot.urdf
  base: planar
  gravity: 9.81
  points:
    hip: {link: torso, offset: [0, 0, 0]}
    right_foot: {link: right_sole, offset: [0, 0, 0]}
    left_foot: {link: left_sole, offset: [0, 0, 0]}
    right_toe: {link: right_toe, offset: [0, 0, 0]}
    left_toe: {link: left_toe, offset: [0, 0, 0]}
    right_heel: {link: right_heel, offset: [0, 0, 0]}
    left_heel: {link: left_heel, offset: [0, 0, 0]}
  springs:
    - {joint: right_spring, stiffness: 20000.0, damping: 200.0, rest: 0.0}
    - {joint: left_spring, stiffness: 20000.0, damping: 200.0, rest: 0.0}

phase_variables:
  step:
    linear: {hip.x: 1.0, right_toe.x: -1.0}
    direction: increasing

x-actuated: &actuated [right_hip, right_knee, right_ankle, left_hip, left_knee, left_ankle]
x-stance-foot: &stance_foot
  {name: stance_foot, point: right_foot, type: planar, friction: 0.6, zmp: {x: [-0.06, 0.12], y: [-0.05, 0.05]}}
x-stance-toe: &stance_toe {name: stance_toe, point: right_toe, type: line, friction: 0.6}
x-hip-velocity: &hip_velocity {name: hip_velocity, linear: {hip.x: 1.0, right_toe.x: -1.0}}
x-outputs:
  - &stance_knee {name: stance_knee, linear: {right_knee: 1.0}}
  - &stance_torso {name: stance_torso_pitch, linear: {right_ankle: -1.0, right_knee: -1.0, right_hip: -1.0}}
  - &swing_knee {name: swing_knee, linear: {left_knee: 1.0}}
  - &stance_ankle {name: stance_ankle, linear: {right_ankle: 1.0}}
  - &swing_ankle {name: swing_ankle, linear: {left_ankle: 1.0}}
  - &swing_slope {name: swing_slope, linear: {right_ankle: -1.0, right_knee: -1.0, right_hip: -1.0, left_hip: 1.0,
                                              left_knee: 0.5}}

domains:
  toe_strike:
    cardinal_nodes: 3
    actuated: *actuated
    contacts:
      - *stance_foot
      - {name: swing_toe, point: left_toe, type: line, friction: 0.6}
    unilateral:
      - {name: swing_heel_height, point: left_heel, axis: z}
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 5
      velocity: *hip_velocity
      position: [*stance_knee, *stance_torso, *swing_knee, *swing_ankle]
  toe_lift:
    cardinal_nodes: 4
    actuated: *actuated
    contacts: [*stance_foot]
    unilateral:
      - {name: swing_toe_height, point: left_toe, axis: z}
      - {name: swing_heel_height, point: left_heel, axis: z}
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 5
      velocity: *hip_velocity
      position: [*stance_knee, *stance_torso, *swing_knee, *swing_ankle, *swing_slope]
  heel_lift:
    cardinal_nodes: 4
    actuated: *actuated
    contacts: [*stance_toe]
    unilateral:
      - {name: stance_heel_height, point: right_heel, axis: z}
      - {name: swing_toe_height, point: left_toe, axis: z}
      - {name: swing_heel_height, point: left_heel, axis: z}
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 5
      position: [*stance_knee, *stance_torso, *swing_knee, *swing_ankle, *swing_slope, *stance_ankle]
  heel_strike:
    cardinal_nodes: 3
    actuated: *actuated
    contacts:
      - *stance_toe
      - {name: swing_heel, point: left_heel, type: line, friction: 0.6}
    unilateral:
      - {name: stance_heel_height, point: right_heel, axis: z}
      - {name: swing_toe_height, point: left_toe, axis: z}
    phase_variable:   # a new phase and new polynomials after the heel's impact
      linear: {hip.x: 1.0, right_toe.x: -1.0}
      direction: increasing
    outputs:
      epsilon: 10.0
      bezier_order: 3   # not the order of heel_lift: its α are not tied to heel_lift's (eq. 39)
      position: [*stance_knee, *stance_torso, *swing_knee, *swing_ankle, *stance_ankle]

edges:
  - name: toe_lift_off
    source: toe_strike
    target: toe_lift
    guard: {contact: swing_toe, direction: falling}
    reset: {impact: none}
  - name: heel_lift_off
    source: toe_lift
    target: heel_lift
    guard: {contact: stance_foot, edge: heel, direction: falling}   # the centre of pressure reaches the toe
    reset: {impact: none}
  - name: heel_strike
    source: heel_lift
    target: heel_strike
    guard: {point: left_heel, axis: z, direction: falling}
    reset: {impact: plastic}
  - name: toe_strike
    source: heel_strike
    target: toe_strike
    guard: {point: left_toe, axis: z, direction: falling}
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
  - {type: point_velocity, point: left_heel, domains: [heel_lift], nodes: last,
     min: [-0.1, -.inf, -0.3], max: [0.4, .inf, 0.0]}
  - {type: point_velocity, point: left_toe, domains: [heel_strike], nodes: last,
     min: [-0.1, -.inf, -0.3], max: [0.4, .inf, 0.0]}

bounds:
  torque: {all: [-150, 150]}
  duration: {toe_strike: [0.02, 0.2], toe_lift: [0.1, 0.5], heel_lift: [0.04, 0.3], heel_strike: [0.02, 0.2]}
  coordinates:
    BasePosX: [-0.5, 1.0]
    BasePosZ: [0.6, 0.85]
    BaseRotY: [-0.4, 0.4]
    right_knee: [0.0, 1.5]
    left_knee: [0.0, 1.5]
  velocities: {all: [-10, 10]}
  desired_velocity: [0.2, 0.6]

solver:
  max_iter: 1500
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
