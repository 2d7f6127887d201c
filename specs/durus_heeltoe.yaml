# DURUS: 2-D heel-toe walking on a boom (paper Sec. V-C): toe strike -> toe lift -> heel lift -> heel strike ->
# (toe strike, relabel) -> ...
#
# HEADER: see the end of this comment block for the counts, written after the spec was checked.
hybridc: 1
name: durus_heeltoe

robot:
  urdf: robots/durus.urdf
  base: floating
  gravity: 9.81
  points:
    pelvis: {link: BaseRotZLink, offset: [0, 0, 0]}
    boom: {link: WaistPitchLink, offset: [0, 0, 0.3]}          # where the boom's slider holds the torso
    right_foot: {link: RightFootContact, offset: [0, 0, 0]}
    right_toe: {link: RightToe, offset: [0, 0, 0]}             # 0.2 m ahead of the contact point
    right_heel: {link: RightHeel, offset: [0, 0, 0]}           # 0.1 m behind it
    left_toe: {link: LeftToe, offset: [0, 0, 0]}
    left_heel: {link: LeftHeel, offset: [0, 0, 0]}
    left_sole_in: {link: LeftFootContact, offset: [0, -0.1, 0]}
    left_sole_out: {link: LeftFootContact, offset: [0, 0.1, 0]}
  springs:
    - {joint: RightFootSpring, stiffness: 50000.0, damping: 400.0, rest: 0.0}
    - {joint: LeftFootSpring, stiffness: 50000.0, damping: 400.0, rest: 0.0}
  added_masses:
    - {name: boom, point: boom, mass: 10.0, axes: [x]}   # slides along the gantry with the torso (assumed)

# τ from the toe strike to the heel strike: the pelvis's forward position relative to the stance toe, which a
# flat and a pivoting stance foot both hold in place
phase_variables:
  step:
    linear: {pelvis.x: 1.0, right_toe.x: -1.0}
    direction: increasing

x-actuated: &actuated [WaistYaw, WaistRoll, WaistPitch,
                       RightHipYaw, RightHipRoll, RightHipPitch, RightKneePitch, RightAnklePitch, RightAnkleRoll,
                       LeftHipYaw, LeftHipRoll, LeftHipPitch, LeftKneePitch, LeftAnklePitch, LeftAnkleRoll]

x-boom: &boom {name: boom, point: boom, hold: [y, roll, yaw]}   # p^y, φ^x, φ^z of t_s
x-stance-foot: &stance_foot
  {name: stance_foot, point: right_foot, type: planar, friction: 0.5, friction_model: cone,
   torsional_friction: 0.1, zmp: {x: [-0.1, 0.2], y: [-0.2, 0.1]}}
x-stance-toe: &stance_toe {name: stance_toe, point: right_toe, type: line, friction: 0.5, friction_model: cone}

x-hip-velocity: &hip_velocity {name: hip_velocity, linear: {pelvis.x: 1.0, right_toe.x: -1.0}}
x-outputs:
  - &skp {name: stance_knee, linear: {RightKneePitch: 1.0}}
  - &stp {name: stance_torso_pitch, linear: {RightAnklePitch: -1.0, RightKneePitch: -1.0, RightHipPitch: -1.0}}
  - &wr {name: waist_roll, linear: {WaistRoll: 1.0}}
  - &wp {name: waist_pitch, linear: {WaistPitch: 1.0}}
  - &wy {name: waist_yaw, linear: {WaistYaw: 1.0}}
  - &nskp {name: swing_knee, linear: {LeftKneePitch: 1.0}}
  - &nsl {name: swing_slope, linear: {RightAnklePitch: -1.0, RightKneePitch: -1.0, RightHipPitch: -1.0,
                                      LeftHipPitch: 1.0, LeftKneePitch: 0.4789}}
  - &nsap {name: swing_ankle_pitch, linear: {LeftAnklePitch: 1.0}}
  - &nslr {name: swing_leg_roll, linear: {RightHipRoll: 1.0, LeftHipRoll: -1.0}}
  - &nsfr {name: swing_foot_roll, linear: {left_sole_out.z: 1.0, left_sole_in.z: -1.0}}
  - &nsfy {name: swing_foot_yaw, linear: {left_toe.y: 1.0, left_heel.y: -1.0}}
  - &sap {name: stance_ankle_pitch, linear: {RightAnklePitch: 1.0}}

domains:
  toe_strike:
    cardinal_nodes: 10
    actuated: *actuated
    contacts:
      - *stance_foot
      - {name: swing_toe, point: left_toe, type: line, friction: 0.5, friction_model: cone}
    holonomic: [*boom]
    unilateral:
      - {name: swing_heel_height, point: left_heel, axis: z}
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 5
      velocity: *hip_velocity
      position: [*skp, *stp, *wr, *wp, *wy, *nskp, *nsap]
  toe_lift:
    cardinal_nodes: 15
    actuated: *actuated
    contacts: [*stance_foot]
    holonomic: [*boom]
    unilateral:
      - {name: swing_heel_height, point: left_heel, axis: z}
      - {name: swing_toe_height, point: left_toe, axis: z}
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 5
      velocity: *hip_velocity
      position: [*skp, *stp, *wr, *wp, *wy, *nskp, *nsl, *nsap, *nslr, *nsfr, *nsfy]
  heel_lift:
    cardinal_nodes: 20
    actuated: *actuated
    contacts: [*stance_toe]
    holonomic: [*boom]
    unilateral:
      - {name: stance_heel_height, point: right_heel, axis: z}
      - {name: swing_heel_height, point: left_heel, axis: z}
      - {name: swing_toe_height, point: left_toe, axis: z}
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 5
      position: [*skp, *stp, *wr, *wp, *wy, *nskp, *sap, *nsl, *nsap, *nslr, *nsfr, *nsfy]
  heel_strike:
    cardinal_nodes: 12
    actuated: *actuated
    contacts:
      - *stance_toe
      - {name: swing_heel, point: left_heel, type: line, friction: 0.5, friction_model: cone}
    holonomic: [*boom]
    unilateral:
      - {name: stance_heel_height, point: right_heel, axis: z}
      - {name: swing_toe_height, point: left_toe, axis: z}
    phase_variable:   # a new τ and new polynomials after the heel's impact
      linear: {pelvis.x: 1.0, right_toe.x: -1.0}
      direction: increasing
    outputs:
      epsilon: 10.0
      bezier_order: 4   # another order than heel_lift's: its α are its own (eq. 39 ties equal orders)
      position: [*skp, *stp, *wr, *wp, *wy, *nskp, *sap, *nsap]

edges:
  - name: toe_lift_off
    source: toe_strike
    target: toe_lift
    guard: {contact: swing_toe, direction: falling}                   # λ_nst^fz = 0
    reset: {impact: none}
  - name: heel_lift_off
    source: toe_lift
    target: heel_lift
    guard: {contact: stance_foot, edge: heel, direction: falling}     # λ_sh^fz = 0: the CoP at the toe line
    reset: {impact: none}
  - name: heel_strike
    source: heel_lift
    target: heel_strike
    guard: {point: left_heel, axis: z, direction: falling}            # p_nsh^z = 0
    reset: {impact: plastic}
  - name: toe_strike
    source: heel_strike
    target: toe_strike
    guard: {point: left_toe, axis: z, direction: falling}             # p_nst^z = 0
    reset:
      impact: plastic
      relabel:   # left <-> right, and the mirror y -> -y flips roll, yaw and the lateral base position
        swap: [[LeftHipYaw, RightHipYaw], [LeftHipRoll, RightHipRoll], [LeftHipPitch, RightHipPitch],
               [LeftKneePitch, RightKneePitch], [LeftAnklePitch, RightAnklePitch],
               [LeftAnkleRoll, RightAnkleRoll], [LeftFootSpring, RightFootSpring]]
        negate: [BasePosY, BaseRotZ, BaseRotX, WaistYaw, WaistRoll, LeftHipYaw, RightHipYaw, LeftHipRoll,
                 RightHipRoll, LeftAnkleRoll, RightAnkleRoll]
      free: [BasePosX]

cost:
  - {type: cost_of_transport, weight: 1.0, distance: BasePosX, smoothing: 0.01}   # eq. (49)

constraints:
  - {type: orientation, link: WaistPitchLink, min: [-0.2, -0.1, -0.1], max: [0.2, 0.4, 0.1]}     # eq. (50)
  - {type: point_velocity, point: left_heel, domains: [heel_lift], nodes: last,
     min: [-0.1, -0.1, -0.25], max: [0.3, 0.1, 0.0]}                                              # eq. (51)
  - {type: point_velocity, point: left_toe, domains: [heel_strike], nodes: last,
     min: [-0.1, -0.1, -0.25], max: [0.3, 0.1, 0.0]}                                              # eq. (51)
  - {type: step_length, point: pelvis, axis: x, value: 0.36}
  - {type: average_velocity, point: pelvis, axis: x, value: 0.35}

bounds:
  torque: {all: [-400, 400]}
  duration: {toe_strike: [0.04, 0.4], toe_lift: [0.1, 0.6], heel_lift: [0.1, 0.6], heel_strike: [0.02, 0.3]}
  coordinates:
    BasePosX: [-0.5, 1.0]
    BasePosY: [-0.3, 0.3]
    BasePosZ: [0.7, 1.0]
    BaseRotZ: [-0.2, 0.2]
    BaseRotY: [-0.4, 0.4]
    BaseRotX: [-0.3, 0.3]
    RightKneePitch: [0.0, 1.5]
    LeftKneePitch: [0.0, 1.5]
  velocities: {all: [-10, 10]}
  desired_velocity: [0.1, 0.8]
  alpha:   # planar motion: the roll and yaw outputs' desired values are 0
    waist_roll: [0, 0]
    waist_yaw: [0, 0]
    swing_leg_roll: [0, 0]
    swing_foot_roll: [0, 0]
    swing_foot_yaw: [0, 0]

solver:
  max_iter: 4000
  tol: 1.0e-6
  constr_viol_tol: 1.0e-8
  linear_solver: mumps
  hessian: exact

initial_guess:
  type: random
  seed: 1
  noise: 0.2
  posture: {BasePosZ: 0.93, RightKneePitch: 0.3, LeftKneePitch: 0.3, RightHipPitch: -0.15,
            LeftHipPitch: -0.15, RightAnklePitch: -0.15, LeftAnklePitch: -0.15, BasePosY: 0.0,
            RightHipRoll: 0.0, LeftHipRoll: 0.0}

verify_tolerance: 1.0e-6

domain_parameters: per_domain
