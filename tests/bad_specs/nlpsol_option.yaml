# expect: nlpsol_option.yaml:63: solver.options.nlpsol.print_time: 'nlpsol.print_time' is not an IPOPT option: hybridc calls IPOPT directly, so CasADi's nlpsol options do not apply
# an option of CasADi's nlpsol, which hybridc does not use
hybridc: 1
name: bad_rabbit

robot:
  urdf: ../../specs/robots/rabbit.urdf
  base: planar
  points:
    right_foot: {link: right_shin, offset: [0, 0, -0.4]}
    left_foot: {link: left_shin, offset: [0, 0, -0.4]}
    hip: {link: torso, offset: [0, 0, 0]}

domains:
  right_stance:
    cardinal_nodes: 3
    actuated: [right_hip, right_knee, left_hip, left_knee]
    contacts:
      - {name: stance_foot, point: right_foot, type: point, friction: 0.6}
    unilateral:
      - {name: swing_foot_height, point: left_foot, axis: z, min: 0.0}
    phase_variable:
      linear: {BaseRotY: 1.0, right_hip: 1.0, right_knee: 0.5}
      direction: increasing
    outputs:
      epsilon: 10.0
      bezier_order: 5
      position:
        - {name: stance_hip, linear: {right_hip: 1.0}}
        - {name: stance_knee, linear: {right_knee: 1.0}}
        - {name: swing_hip, linear: {left_hip: 1.0}}
        - {name: swing_knee, linear: {left_knee: 1.0}}

edges:
  - name: left_strike
    source: right_stance
    target: right_stance
    guard: {point: left_foot, axis: z, direction: falling, min_speed: 0.1}
    reset:
      impact: plastic
      relabel:
        swap: [[right_hip, left_hip], [right_knee, left_knee]]
      free: [BasePosX]

cost:
  - {type: torque_squared, weight: 1.0}

constraints:
  - {type: average_velocity, point: hip, axis: x, value: 0.75}

bounds:
  torque: {all: [-100, 100]}
  duration: {all: [0.2, 1.5]}
  coordinates:
    BasePosZ: [0.4, 1.0]
    BaseRotY: [-0.6, 0.6]
    right_knee: [0.0, 1.5]
    left_knee: [0.0, 1.5]
  velocities: {all: [-20, 20]}

solver:
  max_iter: 100
  options: {mu_strategy: adaptive, nlpsol.print_time: 0}
