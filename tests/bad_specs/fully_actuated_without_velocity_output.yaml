# expect: fully_actuated_without_velocity_output.yaml:24: domains.double_support.outputs: domain 'double_support' has no velocity output and its actuators drive all n - n_v = 7 - 4 = 3 admissible directions of motion, so 3 position outputs would leave nothing for the phase variable to move along (the zero dynamics would be a point); give it a velocity output and 2 position outputs (eqs. 16-17)
# a fully actuated domain (two point feet) with no velocity output: its position outputs fix every direction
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
  double_support:
    cardinal_nodes: 3
    actuated: [right_hip, right_knee, left_hip, left_knee]
    contacts:
      - {name: stance_foot, point: right_foot, type: point, friction: 0.6}
      - {name: swing_foot, point: left_foot, type: point, friction: 0.6}
    phase_variable:
      linear: {BaseRotY: 1.0, right_hip: 1.0, right_knee: 0.5}
      direction: increasing
    outputs:
      epsilon: 10.0
      bezier_order: 5
      position:
        - {name: stance_knee, linear: {right_knee: 1.0}}
        - {name: swing_hip, linear: {left_hip: 1.0}}
        - {name: swing_knee, linear: {left_knee: 1.0}}

edges:
  - name: left_strike
    source: double_support
    target: double_support
    guard: {point: left_foot, axis: z, direction: falling, min_speed: 0.1}
    reset:
      impact: plastic
      relabel:
        swap: [[right_hip, left_hip], [right_knee, left_knee]]
      free: [BasePosX]

cost:
  - {type: torque_squared, weight: 1.0}

constraints:
  - {type: step_length, point: hip, axis: x, value: 0.3}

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

initial_guess:
  type: nominal
  posture: {right_hip: -0.3, left_hip: 0.3}   # the feet apart: both contacts then hold independent rows
