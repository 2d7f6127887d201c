# RABBIT: planar five-link point-foot biped, one-domain periodic walking gait.
#
# Hybrid system (paper Sec. II): one domain, right leg in stance, with an edge back to itself. Left/right are
# relabelled at impact, so the single domain describes every step of a symmetric gait.
# NLP (paper Sec. IV): Hermite–Simpson collocation with q, dq, ddq, u, λ at every node; 13 cardinal nodes give
# 24 intervals and 25 nodes, the size used in published RABBIT comparisons (25 collocation points).
hybridc: 1
name: rabbit

robot:
  urdf: robots/rabbit.urdf       # relative to this file
  base: planar                   # coordinates BasePosX, BasePosZ (m), BaseRotY (rad, torso pitch)
  gravity: 9.81                  # m/s^2 along -z
  points:                        # named points on links: {link, offset in the link frame (m)}
    right_foot: {link: right_shin, offset: [0, 0, -0.4]}   # point foot = end of the tibia
    left_foot: {link: left_shin, offset: [0, 0, -0.4]}
    hip: {link: torso, offset: [0, 0, 0]}                   # the torso origin is the hip

# Joint names are the URDF's. right_* is the stance leg.
domains:
  right_stance:
    cardinal_nodes: 13
    actuated: [right_hip, right_knee, left_hip, left_knee]   # the four motors; the base is unactuated
    contacts:
      # Point foot: holds (x, z) of the foot, 2 holonomic constraints, wrench λ = (λx, λz).
      # Admissibility: λz >= 0 and |λx| <= μ λz (in the plane the pyramid is the exact cone), μ = 0.6 for the
      # ground; the gait is designed with μ - 0.1 so that the closed loop, which follows the collocated
      # trajectory only up to its discretisation error, does not slip where the optimum rides the limit.
      - {name: stance_foot, point: right_foot, type: point, friction: 0.6, friction_margin: 0.1}
    unilateral:
      - {name: swing_foot_height, point: left_foot, axis: z, min: 0.0}   # swing foot above the ground
    # Phase variable: absolute angle of the virtual stance leg (hip to foot); it increases as the hip
    # passes over the stance foot. τ(q) = (θ - θ+)/(θ- - θ+) with θ± decision variables, τ = 0 at the
    # first node and 1 at the last; dθ/dt >= 0 at every node keeps it monotonic.
    phase_variable:
      linear: {BaseRotY: 1.0, right_hip: 1.0, right_knee: 0.5}
      direction: increasing
    outputs:
      epsilon: 10.0              # 1/s, output dynamics y'' + 2ε y' + ε² y = 0 (eq. 21)
      bezier_order: 5
      # eq. (16): m = 4 actuators <= n - n_v = 7 - 2, no velocity output, so 4 position outputs.
      position:
        - {name: stance_hip, linear: {right_hip: 1.0}}
        - {name: stance_knee, linear: {right_knee: 1.0}}
        - {name: swing_hip, linear: {left_hip: 1.0}}
        - {name: swing_knee, linear: {left_knee: 1.0}}

edges:
  - name: left_strike
    source: right_stance
    target: right_stance
    # swing foot height = 0, eq. (12); the strict dH/dt < 0 of the paper as "falling at >= 0.1 m/s"
    guard: {point: left_foot, axis: z, direction: falling, min_speed: 0.1}
    reset:
      impact: plastic            # eqs. (37)-(38) with the impulse δF as a variable
      relabel:
        swap: [[right_hip, left_hip], [right_knee, left_knee]]
        negate: []
      free: [BasePosX]           # dynamics are invariant to horizontal translation: x restarts at the new foot

cost:
  - {type: torque_squared, weight: 1.0}   # ∫ ||u||² dt, Simpson quadrature (eqs. 35-36)

constraints:
  - {type: average_velocity, point: hip, axis: x, value: 0.75}   # m/s, hip displacement over a step / T

bounds:
  torque: {all: [-100, 100]}                    # N m
  duration: {all: [0.2, 1.5]}                   # s, per domain
  coordinates:                                  # m or rad
    BasePosZ: [0.4, 1.0]
    BaseRotY: [-0.6, 0.6]
    right_hip: [-2.0, 2.0]
    left_hip: [-2.0, 2.0]
    right_knee: [0.0, 1.5]                      # knees bend one way only
    left_knee: [0.0, 1.5]
  velocities: {all: [-20, 20]}                  # m/s or rad/s

solver:
  max_iter: 1000
  tol: 1.0e-8
  constr_viol_tol: 1.0e-9
  linear_solver: mumps
  hessian: exact
  print_level: 0

initial_guess: {type: nominal, seed: 0}

verify_tolerance: 1.0e-6          # largest constraint violation accepted by the independent check
