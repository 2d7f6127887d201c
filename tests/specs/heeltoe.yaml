# A small four-domain heel-toe cycle (Sec. V-C in the sagittal plane), solved end to end in the tests, on
# tests/specs/robots/heeltoe_walker.urdf (planar, 9 coordinates, rigid feet). Right is the stance leg.
#   toe_strike  (stance foot flat, swing toe on the ground)
#   -> the swing toe's normal force reaches 0 ->                           toe_lift (stance foot flat)
#   -> the stance heel's force reaches 0, the CoP at the toe (edge guard) -> heel_lift (stance foot on its toe)
#   -> the swing heel strikes: plastic impact ->                          heel_strike (stance toe, swing heel)
#   -> the swing toe strikes: plastic impact, left <-> right ->           toe_strike
#
# Outputs (eq. 16, n = 9, m = 6; in the plane a line contact holds its point's x and z):
#   toe_strike: n_v = 3 + 2, n - n_v = 4 < m: n2 = 4 - 1 = 3 besides the velocity output.
#   toe_lift: n_v = 3, n - n_v = 6 = m: n2 = 6 - 1 = 5.
#   heel_lift: n_v = 2, n - n_v = 7 > m: n2 = m = 6; the foot's pivot on its toe is the zero dynamics.
#   heel_strike: n_v = 2 + 2, n - n_v = 5 < m: without a velocity output eq. (16) would ask for 5 position
#     outputs, and y2 = 0 would then fix the configuration: the zero dynamics a point, nothing for τ to move
#     along (hybridc rejects it). With the hip's velocity output, n2 = 5 - 1 = 4.
# Phase variable: the hip's forward position over the stance toe, linearised in the absolute pitch angles of the
# stance foot (pivoting on its toe), shank and thigh, La φ_f + Lc (φ_f - ankle) + Lt (BaseRotY + hip) with
# φ_f = BaseRotY + hip + knee + ankle, La = 0.1 m (sole to ankle), Lc = Lt = 0.35 m; one τ over the step.
# heel_strike has Bézier polynomials of its own (order 3) after the heel's impact.
hybridc: 1
name: heeltoe

robot:
  urdf: robots/heeltoe_walker.urdf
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

phase_variables:
  step:
    linear: {BaseRotY: 0.8, right_hip: 0.8, right_knee: 0.45, right_ankle: 0.1}
    direction: increasing

x-actuated: &actuated [right_hip, right_knee, right_ankle, left_hip, left_knee, left_ankle]
x-stance-foot: &stance_foot
  {name: stance_foot, point: right_foot, type: planar, friction: 0.6, zmp: {x: [-0.06, 0.12], y: [-0.05, 0.05]}}
x-stance-toe: &stance_toe {name: stance_toe, point: right_toe, type: line, friction: 0.6}
x-hip-velocity: &hip_velocity {name: hip_velocity, linear: {BaseRotY: 0.8, right_hip: 0.8, right_knee: 0.45, right_ankle: 0.1}}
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
      position: [*stance_knee, *stance_torso, *swing_knee]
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
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 3   # new polynomials after the heel's impact: eq. (39) ties α of equal orders only
      velocity: *hip_velocity   # fully actuated: the hip's speed is what moves the phase (see the header)
      position: [*stance_knee, *stance_torso, *swing_knee, *swing_ankle]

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
    guard: {point: left_heel, axis: z, direction: falling, min_speed: 0.05}
    reset: {impact: plastic}
  - name: toe_strike
    source: heel_strike
    target: toe_strike
    guard: {point: left_toe, axis: z, direction: falling, min_speed: 0.05}
    reset:
      impact: plastic
      relabel:
        swap: [[left_hip, right_hip], [left_knee, right_knee], [left_ankle, right_ankle]]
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
