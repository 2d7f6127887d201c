# DURUS: 2-D heel-toe walking on a boom (paper Sec. V-C), the full 3-D model held in the sagittal plane:
#   toe_strike  (stance foot flat, swing toe on the ground)  -> the swing toe's normal force reaches 0 ->
#   toe_lift    (stance foot flat)                           -> the stance heel's force reaches 0 (CoP at the toe) ->
#   heel_lift   (stance foot on its toe line)                -> the swing heel strikes (plastic impact) ->
#   heel_strike (stance toe and swing heel lines)            -> the swing toe strikes (plastic impact, relabel) ->
#   toe_strike ...
# Model: specs/robots/durus.urdf, 23 coordinates (see specs/durus_flat.yaml for the coordinates, the angle
# conventions and the springs). The boom holds the torso point t_s (0.3 m above the waist joints) in y, roll
# and yaw in every domain (`holonomic: boom`), and its inertia moves with t_s along x (`added_masses: boom`).
#
# Holonomic sets (n_v): exactly the paper's η_ts, η_tl, η_hl, η_hs: 6 + 5 + 3 = 14, 6 + 3 = 9, 5 + 3 = 8 and
# 5 + 5 + 3 = 13. A `line` contact holds the toe or heel point and the foot's roll and yaw; the foot pitches
# about the line.
#
# Outputs (eq. 16 with rank [B Jᵀ] at the nominal posture, n = 23, m = 15; `hybridc check` computes it):
#   toe_strike: n_v = 14, rank 22 (both springs extend under a rising pelvis), n2 = 22 - 14 - 1 = 7: the
#     paper's six of O_ts and the swing ankle pitch (nsap). The paper's O_ts leaves the swing ankle to the zero
#     dynamics, but the ankle's motor drives the swing foot's pitch about its toe: without the output the
#     domain would have a direction of motion that the actuators reach and no output fixes.
#   toe_lift: n_v = 9, rank 21 (the swing spring is passive), n2 = 21 - 9 - 1 = 11: the paper's O_tl.
#   heel_lift: n_v = 8, rank 20 (the swing spring; the stance foot pivots on its toe), n2 = 20 - 8 = 12: O_hl.
#   heel_strike: n_v = 13, rank 21: the paper's O_hs has 8 position outputs and no velocity output, which
#     leaves only the two passive modes of the springs (rank 21 < 23) to the zero dynamics: with the stance toe
#     and the swing heel on the ground and every joint an output, the hip could move forward only as far as the
#     springs deflect, and the phase variable with it. hybridc's heel_strike regulates the hip's velocity
#     instead of the stance ankle pitch: n2 = 21 - 13 - 1 = 7, O_hs without sap, and y1.
# The stance leg's roll and yaw outputs of the flat-footed gait (sar, str, shy) are left out as in the paper:
# with the boom holding the torso's roll and yaw they are fixed by the holonomic constraints.
#
# Phase variable: the hip's forward position over the stance toe, linearised in the absolute pitch angles of
# the stance foot (φ_f = BaseRotY + hip + knee + ankle pitch, which a flat foot holds at 0 and which grows as the
# heel lifts), shank and thigh: δp_hip = La φ_f + Lc (φ_f - ankle) + Lt (BaseRotY + hip) with La = 0.2195 m (sole
# to ankle), Lc = 0.34 m, Lt = 0.37 m. One τ runs over the whole step, so that the outputs that toe_strike,
# toe_lift and heel_lift share follow one Bézier polynomial of order 5. After the heel's impact, heel_strike has
# polynomials of its own (order 4, so eq. 39 does not tie its α to heel_lift's): its outputs start on the zero
# dynamics whatever the impact does to their velocities, and a shared α would have to satisfy ẏ2 = 0 after the
# impact as well. The velocity output y1 = d/dt δp_hip - v_d acts on toe_strike and toe_lift, as in the paper,
# and on heel_strike (above).
#
# NLP size (`hybridc check specs/durus_heeltoe.yaml`): 10677 variables, 11392 constraints, 218453 Jacobian
# non-zeros with one parameter block per domain (`domain_parameters: per_domain`, at the end); with the paper's
# per-node copies (`--set domain_parameters=per_node`) 17279 variables and 17999 constraints; the paper reports
# 21309 and 22721. The node counts are the paper's (10, 15, 20, 12 cardinal nodes: 110 nodes), so the
# difference, 4030 variables and 4722 constraints (about 37 and 43 per node), is in what the paper copies at
# every node, which it does not list: hybridc copies P = (T, α, v_d, θ±, d) of the domain's own outputs only, and
# the holonomic constants η̄ (but the contacts' heights, which the ground holds) and the impulses once per domain
# or edge.
#
# Gait: the paper's 0.36 m step at 0.35 m/s, imposed (`step_length`, `average_velocity`); Table I's torso and
# impact-velocity bounds, the latter at both strikes (eq. 51): the swing heel at heel strike, the swing toe at
# toe strike. The swing leg's roll and yaw outputs (nslr, nsfr, nsfy) have desired values 0 through their α
# bounds, as in the paper. The waist's roll and yaw (wr, wy) are bounded to ±0.05 rad instead of pinned:
# DURUS's legs are not symmetric about their own planes (the mass matrix couples each leg's roll and yaw to its
# pitch by up to 0.69 of 90), so a strike moves the waist's roll and yaw a little even in a planar gait, and
# with pinned coefficients their ẏ2+ = 0 after each impact (eq. 28) is nearly implied by the other rows
# (relative residual 5e-3 and 6e-4; `hybridc check --set bounds.alpha.waist_roll=[0,0]` warns). Those nearly
# dependent rows left IPOPT regularising with δ_w up to 1e13 and drove the impulses to 0.
# Impulses: at heel strike (`impulse: landing`) the swing heel's impulse is compressive and in its friction
# pyramid; the stance toe, which stays down, takes what the impact gives. At toe strike (`impulse: free`) both
# take what the impact gives, as in the paper's eq. (38). The optimum lands the toe softly: a landing pyramid
# there holds a zero impulse with all five rows active on three components (two exact dependencies at the
# optimum), and from the seeded start IPOPT's iterations stalled with dual infeasibilities of 1e3 there; with
# the paper's eq. (38) alone the same start converges (bench/README.md, Heel-toe). summary.json lists every
# impulse and the friction it needs (`gait.impacts`): the toe strike's is small (0.10-0.23 N s against 80 kg)
# but asks for a friction of about 1.9, which μ = 0.5 does not give, and the rear toe pulls by about 1e-3 N s.
# Cost of transport: |u q̇| smoothed with s = 0.1 W (the flat gait's 0.01 W leaves IPOPT creeping among the
# kinks of the ankles' powers that cross 0 in heel_lift, dual infeasibility stuck at 2e-2 for 2000
# iterations; from the same iterate s = 0.1 W converges in 85). The smoothed objective is below the true CoT by
# at most 14 s / (m g d) over the cycle, and summary.json reports the unsmoothed mechanical CoT.
# Barrier: IPOPT's adaptive μ (`mu_strategy: adaptive`). With the monotone default the cost of transport
# (about 0.07) is small beside the barrier terms of some 4000 inequality rows at μ = 0.1, and the iterations
# wander there for hundreds of iterations.
# Heel-strike friction: the heel's landing impulse rides its pyramid's edge at the optimum (|δF_t| = μ δF_n), so
# that a step of the closed loop from a perturbed state asked for up to 1.7e-4 N s more friction than μ gives;
# `friction_margin: 0.05` designs the heel's contact with μ = 0.45 and the closed loop judges it against 0.5.
# With it seeds 1-5 converge in 2416, 317, 182, 263 and 266 iterations (bench/README.md, Heel-toe); seed 1 to
# another optimum, whose swing heel lands with 1e-5 N. The spec starts from seed 3.
# Closed loop: under eq. (19) alone the Poincaré map, without the boom's three held values that every step
# carries, has an eigenvalue of -1.0004. The paper's swing-leg roll output nslr = φ_rh - φ_lh places the swing
# foot against the stance leg, and with the torso held by the boom nothing places the feet against the torso:
# a sideways offset of both feet from the boom is carried from step to step (its eigenvector has both legs' hip
# and ankle rolls in the same sense), mirrored by the relabelling. The event-based law (`stabilize`, at the end)
# moves α_4, α_5 of nslr at every toe strike, which places the next foot against that offset.
#
# Assumptions (values not published): the boom's mass, 10 kg moving with t_s along x (a few metres of
# aluminium tube and its carriage); the foot springs as in specs/durus_flat.yaml (50 kN/m, 400 N s/m).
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

# τ from the toe strike to the heel strike: the hip's forward position over the stance toe, linearised in the
# absolute pitch angles of the stance foot (pivoting on its toe), shank and thigh (see the header)
phase_variables:
  step:
    linear: {BaseRotY: 0.9295, RightHipPitch: 0.9295, RightKneePitch: 0.5595, RightAnklePitch: 0.2195}
    direction: increasing

x-actuated: &actuated [WaistYaw, WaistRoll, WaistPitch,
                       RightHipYaw, RightHipRoll, RightHipPitch, RightKneePitch, RightAnklePitch, RightAnkleRoll,
                       LeftHipYaw, LeftHipRoll, LeftHipPitch, LeftKneePitch, LeftAnklePitch, LeftAnkleRoll]

x-boom: &boom {name: boom, point: boom, hold: [y, roll, yaw]}   # p^y, φ^x, φ^z of t_s
x-stance-foot: &stance_foot
  {name: stance_foot, point: right_foot, type: planar, friction: 0.5, friction_model: cone,
   torsional_friction: 0.1, zmp: {x: [-0.1, 0.2], y: [-0.2, 0.1]}}
x-stance-toe: &stance_toe {name: stance_toe, point: right_toe, type: line, friction: 0.5, friction_model: cone}

x-hip-velocity: &hip_velocity   # y1 = d/dt δp_hip - v_d
  {name: hip_velocity, linear: {BaseRotY: 0.9295, RightHipPitch: 0.9295, RightKneePitch: 0.5595,
                                RightAnklePitch: 0.2195}}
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
      - {name: swing_heel, point: left_heel, type: line, friction: 0.5, friction_model: cone,
         friction_margin: 0.05}   # the landing impulse rides the friction limit (header)
    holonomic: [*boom]
    unilateral:
      - {name: stance_heel_height, point: right_heel, axis: z}
      - {name: swing_toe_height, point: left_toe, axis: z}
    phase_variable: step
    outputs:
      epsilon: 10.0
      bezier_order: 4   # new polynomials after the heel's impact: eq. (39) ties α of equal orders only
      velocity: *hip_velocity   # in place of the paper's stance ankle pitch (see the header)
      position: [*skp, *stp, *wr, *wp, *wy, *nskp, *nsap]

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
    reset: {impact: plastic, impulse: landing}
  - name: toe_strike
    source: heel_strike
    target: toe_strike
    guard: {point: left_toe, axis: z, direction: falling}             # p_nst^z = 0
    reset:
      impact: plastic
      impulse: free                                                    # eq. (38) alone (header)
      relabel:   # left <-> right, and the mirror y -> -y flips roll, yaw and the lateral base position
        swap: [[LeftHipYaw, RightHipYaw], [LeftHipRoll, RightHipRoll], [LeftHipPitch, RightHipPitch],
               [LeftKneePitch, RightKneePitch], [LeftAnklePitch, RightAnklePitch],
               [LeftAnkleRoll, RightAnkleRoll], [LeftFootSpring, RightFootSpring]]
        negate: [BasePosY, BaseRotZ, BaseRotX, WaistYaw, WaistRoll, LeftHipYaw, RightHipYaw, LeftHipRoll,
                 RightHipRoll, LeftAnkleRoll, RightAnkleRoll]
      free: [BasePosX]

cost:
  - {type: cost_of_transport, weight: 1.0, distance: BasePosX, smoothing: 0.1}    # eq. (49); s: header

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
  alpha:   # planar motion: the swing leg's roll and yaw outputs' desired values are 0, the waist's near 0
    waist_roll: [-0.05, 0.05]
    waist_yaw: [-0.05, 0.05]
    swing_leg_roll: [0, 0]
    swing_foot_roll: [0, 0]
    swing_foot_yaw: [0, 0]

solver:
  max_iter: 4000
  tol: 1.0e-6
  constr_viol_tol: 1.0e-8
  linear_solver: mumps
  hessian: exact
  options: {mu_strategy: adaptive}   # header

initial_guess:
  type: random
  seed: 3   # header (heel-strike friction)
  noise: 0.2
  posture: {BasePosZ: 0.93, RightKneePitch: 0.3, LeftKneePitch: 0.3, RightHipPitch: -0.15,
            LeftHipPitch: -0.15, RightAnklePitch: -0.15, LeftAnklePitch: -0.15, BasePosY: 0.0,
            RightHipRoll: 0.0, LeftHipRoll: 0.0}

# The event-based law of the closed loop (docs/simulation.md, header): at every toe strike, α_4 and α_5 of the
# swing leg's roll change by δα = -K (ξ - ξ*), K from discrete LQR on the Poincaré map where the boom's held
# values keep theirs.
stabilize:
  outputs: [swing_leg_roll]
  coefficients: [4, 5]

verify_tolerance: 1.0e-6

domain_parameters: per_domain
