# REMUS 100 — Prestero (2001), MIT/WHOI MS thesis "Verification of a six-degree of freedom
# simulation model for the REMUS autonomous underwater vehicle", tables of Ch. 4 and App. A.
# All values SI (kg, m, s, N, rad); keys that carry another unit say it (_deg, _knots, _rpm).
# Body origin at the centre of buoyancy (CB); inertia about that origin.
name: remus100
label: "REMUS 100 (Prestero 2001 model)"
estimate: false
source: >-
  Prestero, T. (2001), MS thesis MIT/WHOI, Tables 4.x and Appendix A (hydrodynamic
  coefficients), as transcribed consistently in public models; axial drag (Cd = 0.42, hull
  with appendages) and propeller from Allen et al. (2000) calibration in the Q(n, Va) form;
  Munk-moment treatment and thrust deduction after Fossen (2021) (see notes); fin servos, propeller motor and autopilot are
  mtvsim's own choices (no published source).
notes:
  - >-
    Table inconsistency: on the axisymmetric hull Yvv must equal Zww and Mqq must equal Nrr.
    The thesis lists Yvv = -1.31e3 but Zww = -1.31e2, and Mqq = -188 but Nrr = -94.0. We use
    Yvv = Zww = -131 kg/m (strip theory with cross-flow drag coefficient 1.1 gives about
    -131, and several public models use it; -1310 is a decimal slip) and Mqq = Nrr = -94.0
    kg m^2/rad^2 (Prestero checked the horizontal-plane model against turning trials; at the
    vehicle's pitch and yaw rates the quadratic term is small either way).
  - >-
    The combined lift coefficients (Yuv, Yur, Zuw, Zuq, Muw, Muq, Nuv, Nur) are Prestero's
    totals, which include the added-mass (Munk) parts. mtvsim computes the added-mass
    Coriolis forces from the full added-mass matrix (Fossen, energy conserving), so the
    loader subtracts those parts from the totals (combined_lift_includes_added_mass: true).
    Prestero's separate added-mass cross terms (Xwq, Xqq, Xvr, Xrr, Ywp, Ypq, Zvp, Zrp, Mvp,
    Mrp, Nwp, Npq) follow from the added-mass matrix and are not read; note the table's
    Mrp = +4.86 differs slightly from Kpdot - Nrdot = +4.81 used here.
  - >-
    Prestero gives no aileron (roll) fin coefficient: Kuuda is derived as 4 fins x (Yuudr/2
    per fin) x 0.12 m (fin centre of pressure radius) = 2 x 0.12 x Yuudr.
  - >-
    Axial drag: Prestero's Xuu = -1.62 kg/m is his bare-hull estimate (no fins, transducers or
    other appendages); with it the Allen et al. (2000) propeller drives the vehicle at 3.4 m/s
    at 1525 rpm where the field figure is 2.5 m/s. We use instead the whole-vehicle axial drag
    coefficient Cd = 0.42 on the frontal area from Allen et al. (2000), as Fossen's public
    REMUS 100 model does (PythonVehicleSimulator, remus100.py): Xuu = -0.5 rho Cd Af =
    -0.5 x 1030 x 0.42 x 0.0285 = -6.16 kg/m, 3.8 x the bare hull. With the thrust deduction
    t = 0.1 (also Fossen's) the straight run is 2.55 m/s at 1525 rpm, 1.67 at 1000 and 0.83 at
    500: speed proportional to rpm, as a quadratic propeller law against quadratic drag
    implies (`mtvsim maneuver speed --vehicle remus100 --rpm 1525`).
  - >-
    The thesis propeller is a constant Xprop = 3.86 N, Kprop = -0.543 N m (1.54 m/s steady on
    Prestero's Xuu); mtvsim uses the Allen et al. (2000) open-water fit instead so that rpm
    matters.
  - >-
    Munk moment (munk_moment_fraction: 0). The potential-flow (Munk) yaw and pitch moments,
    Nuv_a = -(Xudot - Yvdot) = -34.6 and Muw_a = +34.6 kg, are larger than the restoring lift
    of the four fins (Nuv_f = +6.2): with Prestero's totals (Nuv = -24.0, Nur = -2.0) the
    linearised sway-yaw dynamics with the fins fixed have an eigenvalue of +1.66 1/s at
    2.5 m/s (stability index Yv Nr - Nv (Yr - m u) = -549 u^2 < 0), so the hull spirals on
    its own at about 26 deg/s even at zero rudder; the field vehicle runs straight. Potential
    flow overstates the Munk moment of a real hull, whose afterbody flow separates (the
    reason slender-body theory is corrected by viscous cross-flow, Allen and Perkins 1951,
    NACA TR 1048). Fossen's REMUS 100 and torpedo models (PythonVehicleSimulator, after
    Fossen 2021, Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed.) set the
    Munk terms of C_A to zero for this reason ("CA-terms in roll, pitch and yaw can
    destabilize the model if quadratic rotational damping is missing"); we follow that
    choice with munk_moment_fraction = 0 (the loader cancels the Munk parts through Nuv and
    Muw; C_A keeps them, so the ideal-fluid terms still conserve energy). The hull is then
    directionally stable (eigenvalues -0.91 +/- 1.70i 1/s at 2.5 m/s); it stays stable up to a
    fraction of about 0.37. The result is checked against Fossen's trials: turning diameters
    at 5/10/15 deg rudder and 1525 rpm near his 81/49/37 m (`mtvsim maneuver turn --vehicle
    remus100 --speed-knots 4.86 --rudder-deg 10`), and `mtvsim maneuver spiral` finds no
    hysteresis loop. A copy of this file with munk_moment_fraction: 1 reproduces Prestero's
    unstable totals (tests/test_vehicle_maneuvers.py uses it).
rigid_body:
  mass_kg: 30.48
  weight_n: 299.0
  buoyancy_n: 308.0
  length_m: 1.33
  diameter_m: 0.191
  frontal_area_m2: 0.0285
  rho_kg_m3: 1030.0
  r_g_m: [0.0, 0.0, 0.0196]      # CG below CB
  r_b_m: [0.0, 0.0, 0.0]
  inertia_kg_m2: {Ixx: 0.177, Iyy: 3.45, Izz: 3.45, Ixy: 0.0, Ixz: 0.0, Iyz: 0.0}
added_mass:
  Xudot: -0.93
  Yvdot: -35.5
  Zwdot: -35.5
  Kpdot: -0.0704
  Mqdot: -4.88
  Nrdot: -4.88
  Yrdot: 1.93
  Zqdot: -1.93
  Mwdot: -1.93
  Nvdot: 1.93
combined_lift_includes_added_mass: true
munk_moment_fraction: 0.0     # see notes: Fossen's choice; 1.0 gives Prestero's unstable totals
# One set: Prestero's model is speed independent.
hydrodynamic_sets:
  - speed_knots: 2.9158         # 1.5 m/s, the speed Prestero's coefficients were made for
    Xuu: -6.16                  # Allen et al. (2000) Cd = 0.42 on Af (hull + appendages); notes
    Xu: 0.0
    Yvv: -131.0
    Yrr: 0.632
    Yuv: -28.6
    Yur: 5.22
    Yv: 0.0
    Yr: 0.0
    Zww: -131.0
    Zqq: -0.632
    Zuw: -28.6
    Zuq: -5.22
    Zw: 0.0
    Zq: 0.0
    Kpp: -0.130
    Kp: 0.0
    Mww: 3.18
    Mqq: -94.0
    Muw: 24.0
    Muq: -2.00
    Mw: 0.0
    Mq: 0.0
    Nvv: -3.18
    Nrr: -94.0
    Nuv: -24.0
    Nur: -2.00
    Nv: 0.0
    Nr: 0.0
    Yuudr: 9.64
    Zuude: -9.64
    Kuuda: 2.3136
    Muude: -6.15
    Nuudr: -6.15
propeller:
  source: "Allen et al. (2000) calibration in the Q(n, Va) form (vehicle-facts.md)"
  diameter_m: 0.14
  Tnn: 0.1800          # N/rps^2
  TnVa: -1.175         # N/(rps m/s)
  Qnn: 3.863e-3        # N m/rps^2
  QnVa: -2.306e-2      # N m/(rps m/s)
  wake_factor: 0.944   # Va = wake_factor * u_r
  thrust_deduction: 0.1  # hull feels (1 - t) T (Fossen's remus100.py, t_prop = 0.1)
  motor:               # mtvsim choice: speed loop on a torque-limited motor
    inertia_kg_m2: 0.005        # rotor + propeller + entrained water
    speed_gain_nm_per_rps: 0.15 # torque per rev/s of speed error (about 4.8 rad/s loop)
    max_torque_nm: 1.5
    max_rpm: 1600.0
    min_rpm: 0.0
fins:
  source: "mtvsim choice (DC servo through a position loop; no published REMUS data)"
  max_angle_deg: 15.0
  max_rate_deg_s: 40.0
  servo:
    resistance_ohm: 2.0
    torque_constant_nm_per_a: 0.2
    back_emf_v_s_per_rad: 0.2
    gear_ratio: 150.0
    inertia_kg_m2: 11.25          # at the fin shaft, motor rotor reflected
    friction_nm_s_per_rad: 0.0
    max_voltage_v: 24.0
    position_gain_v_per_rad: 469.0
autopilot:
  source: "mtvsim choice, tuned in simulation"
  rate_hz: 25.0
  reference_speed_knots: 2.9158
  schedule_exponent: 1.0         # fin-loop gains x (U_ref/U)^exponent ...
  schedule_min: 0.25             # ... clipped to [min, max]
  schedule_max: 4.0
  yaw_rate_gain_s: 2.0           # rad rudder per rad/s yaw-rate error (retuned for the stable hull)
  heading_gain: 4.0              # rad rudder per rad heading error (integral of rate error)
  max_heading_error_deg: 10.0
  max_rudder_deg: 15.0
  depth_gain_rad_per_m: 0.35
  depth_integral_gain_rad_per_m_s: 0.01
  max_depth_integral_m_s: 30.0
  max_pitch_deg: 20.0
  pitch_gain: 2.0                # rad elevator per rad pitch error
  pitch_rate_gain_s: 1.0
  max_elevator_deg: 15.0
  roll_gain: 1.0
  roll_rate_gain_s: 0.5
  max_aileron_deg: 5.0
  speed_gain_rps_per_mps: 4.0
  speed_integral_gain_rps_per_m: 0.5
  max_speed_integral_m: 20.0
limits:
  max_yaw_rate_deg_s: 4.0
  max_yaw_rate_reason: >-
    autopilot setting: below the hull's hard-over rate at the slowest speed (about 5 deg/s at
    1.5 m/s, maneuver turn --rudder-deg 15), so that the yaw loop keeps rudder in hand and
    the stern planes keep the depth in a turn
  min_speed_knots: 3.9          # 2.0 m/s: below it the 9 N of net buoyancy needs most of the
                                # stern planes and a turn loses depth (1.5 m/s: 19 m)
  max_speed_knots: 4.86
integrator:
  substeps: 2          # RK4 substeps per 0.04 s base step
