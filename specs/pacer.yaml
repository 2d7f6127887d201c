# PACER: a 3-D point-foot biped (specs/robots/pacer.urdf), one-domain periodic walking gait.
#
# Model: 12 coordinates: floating base (BasePosX/Y/Z, Z-Y-X Euler angles BaseRotZ/Y/X of the torso), and per
# leg a hip roll, a hip pitch and a knee, all six actuated. Point feet, 20 kg, legs 0.90 m, hips 0.20 m apart.
#
# Hybrid system: one domain, right leg in stance, with an edge back to itself. At the impact left and right
# are relabelled with the sagittal mirror y -> -y (the rolls, the yaw and BasePosY change sign), so the single
# domain describes every step of a symmetric gait.
#
# Outputs (eq. 16): n = 12, the stance point holds n_v = 3, m = 6 <= n - n_v = 9, so 6 position outputs: the
# torso's pitch and roll, the stance knee, the swing hip's pitch and knee, and the swing foot's lateral offset
# from the stance foot, whose Bézier coefficients are bounded (bounds.alpha) to keep the feet apart. The
# stance leg's pitch and roll about the foot and the yaw are the underactuated coordinates: a point foot
# takes no moment, so nothing holds the heading.
#
# Stability: the closed loop of eq. (19) alone is unstable on this gait (Poincaré max |eigenvalue| > 1); the
# `stabilize` section adds an event-based law (docs/simulation.md): at every impact the last Bézier
# coefficients of the swing hip's pitch and the swing foot's lateral offset, where the swing foot lands,
# are corrected from the state's deviation on the Poincaré section, with a gain from discrete LQR.
hybridc: 1
name: pacer

robot:
  urdf: robots/pacer.urdf        # relative to this file
  base: floating                 # BasePosX/Y/Z (m), BaseRotZ/Y/X (rad, Z-Y-X Euler angles)
  gravity: 9.81
  points:
    right_foot: {link: right_foot, offset: [0, 0, 0]}   # the end of the shin
    left_foot: {link: left_foot, offset: [0, 0, 0]}
    hip: {link: torso, offset: [0, 0, 0]}                # the middle of the hip line

domains:
  right_stance:
    cardinal_nodes: 9
    actuated: [right_hip_roll, right_hip_pitch, right_knee, left_hip_roll, left_hip_pitch, left_knee]
    contacts:
      # the stance point holds (x, y, z); friction pyramid with μ = 0.6, designed with μ - 0.1
      - {name: stance_foot, point: right_foot, type: point, friction: 0.6, friction_margin: 0.1}
    unilateral:
      - {name: swing_foot_height, point: left_foot, axis: z, min: 0.0}
    # the stance leg's sagittal angle (torso pitch + hip + half the knee), as RABBIT's
    phase_variable:
      linear: {BaseRotY: 1.0, right_hip_pitch: 1.0, right_knee: 0.5}
      direction: increasing
    outputs:
      epsilon: 10.0              # 1/s
      bezier_order: 5
      position:
        - {name: torso_pitch, linear: {BaseRotY: 1.0}}
        - {name: torso_roll, linear: {BaseRotX: 1.0}}
        - {name: stance_knee, linear: {right_knee: 1.0}}
        - {name: swing_hip_pitch, linear: {left_hip_pitch: 1.0}}
        - {name: swing_knee, linear: {left_knee: 1.0}}
        - {name: swing_lateral, linear: {left_foot.y: 1.0, right_foot.y: -1.0}}   # m, left of the stance foot

edges:
  - name: foot_strike
    source: right_stance
    target: right_stance
    guard: {point: left_foot, axis: z, direction: falling, min_speed: 0.1}
    reset:
      impact: plastic
      relabel:                   # left <-> right, and the mirror y -> -y
        swap: [[right_hip_roll, left_hip_roll], [right_hip_pitch, left_hip_pitch], [right_knee, left_knee]]
        negate: [BasePosY, BaseRotZ, BaseRotX, left_hip_roll, right_hip_roll]
      free: [BasePosX]           # x restarts at the new stance foot

cost:
  - {type: torque_squared, weight: 1.0}

constraints:
  - {type: average_velocity, point: hip, axis: x, value: 0.5}   # m/s

bounds:
  torque: {all: [-60, 60]}                    # N m
  duration: {all: [0.35, 1.0]}                # s; the torque cost favours short steps, and takes the shortest
  coordinates:
    BasePosZ: [0.6, 0.95]
    BaseRotZ: [-0.3, 0.3]
    BaseRotY: [-0.5, 0.5]
    BaseRotX: [-0.3, 0.3]
  velocities: {all: [-20, 20]}
  alpha:
    swing_lateral: [0.15, 0.25]               # m: the feet stay 0.15-0.25 m apart

solver:
  max_iter: 1000
  tol: 1.0e-8
  constr_viol_tol: 1.0e-9
  linear_solver: mumps
  hessian: exact
  print_level: 0

initial_guess: {type: nominal, seed: 0}

# The event-based law of the closed loop (docs/simulation.md): at every impact, α_2..α_5 of the swing foot's
# placement outputs change by δα = -K (ξ - ξ*), K from discrete LQR on the Poincaré map.
stabilize:
  outputs: [swing_hip_pitch, swing_lateral]
  weights: {state: 1.0, parameters: 1.0}

verify_tolerance: 1.0e-6
