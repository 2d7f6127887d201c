# a robot section to include
robot:
  urdf: ../../../specs/robots/rabbit.urdf
  base: planar
  points:
    right_foot: {link: right_shin, offset: [0, 0, -0.4]}
    left_foot: {link: left_shin, offset: [0, 0, -0.4]}
    hip: {link: torso, offset: [0, 0, 0]}

