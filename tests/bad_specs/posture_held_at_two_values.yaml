# expect: posture_held_at_two_values.yaml:32: domains.right_stance.outputs.position[3].posture.right_knee: posture output 'knees_right_knee' is held at 0.4 here and at 0.3 at posture_held_at_two_values.yaml:31: domains.right_stance.outputs.position[2].posture.right_knee; declare the posture once under the top-level 'outputs' and refer to it by name
# one posture output held at two values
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
        - {name: swing_hip, linear: {left_hip: 1.0}}
        - {name: knees, posture: {right_knee: 0.3}}
        - {name: knees, posture: {right_knee: 0.4, left_knee: 0.3}}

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
