# Fixture of tests/test_spec.py: anchors, aliases and merge keys. Two domains share their outputs by alias;
# contacts and domain settings are merged from anchored mappings.
hybridc: 1
name: anchors
robot:
  urdf: robots/rabbit.urdf
  base: planar
  points:
    right_foot: {link: right_shin, offset: &foot_offset [0, 0, -0.4]}
    left_foot: {link: left_shin, offset: *foot_offset}
    hip: {link: torso, offset: [0, 0, 0]}
domains:
  right_stance: &stance
    cardinal_nodes: 7
    actuated: &motors [right_hip, right_knee, left_hip, left_knee]
    contacts:
      - &foot_contact {name: stance_foot, point: right_foot, type: point, friction: 0.6}
    phase_variable:
      linear: {BaseRotY: 1.0, right_hip: 1.0, right_knee: 0.5}
      direction: increasing
    outputs: &outputs
      epsilon: 10.0
      bezier_order: 4
      position:
        - {name: right_hip, linear: {right_hip: 1.0}}
        - {name: right_knee, linear: {right_knee: 1.0}}
        - {name: left_hip, linear: {left_hip: 1.0}}
        - {name: left_knee, linear: {left_knee: 1.0}}
  left_stance:
    <<: *stance
    cardinal_nodes: 11
    contacts:
      - {<<: *foot_contact, point: left_foot}
    outputs: *outputs
edges:
  - source: right_stance
    target: left_stance
    guard: &guard {point: left_foot, axis: z, direction: falling}
    reset: &reset {impact: plastic, free: [BasePosX]}
  - source: left_stance
    target: right_stance
    guard: {<<: *guard, point: right_foot}
    reset: *reset
