# Planar MPC prediction model; generated, do not edit by hand.
vehicle: remus100
vehicle_label: REMUS 100 (Prestero 2001 model)
speed_mps: 1.543332
speed_knots: 3.0
max_yaw_rate_rad_s: 0.17453292519943295
dt_s: 0.5
model:
  a_re: -0.027059464162435848
  a_rr: -1.1774593832298055
  a_rv: -0.09685305988557096
  b_r: 0.6514974785843887
  a_ve: 0.04189868975078159
  a_vr: 1.282098905245978
  a_vv: 0.10254235378703434
  b_v: -0.9066888721723145
units:
  a_re: 1/s^2
  a_rr: 1/s
  a_rv: rad/m/s
  b_r: 1/s
  a_ve: m/s^2/rad
  a_vr: m/s/rad
  a_vv: 1/s
  b_v: m/rad
residual:
  position_rms_m: 13.887334707034352
  position_max_m: 58.29403967232656
  heading_rms_rad: 0.4917779959939767
  equation_error_start_position_rms_m: 84.7027875273321
  windows: 80
  window_s: 60.0
runs:
- maneuver_step_+10.00deg_s
- maneuver_step_-10.00deg_s
- maneuver_step_+5.00deg_s
- maneuver_turn_360
- turn_90
- random_2s
seed: 20260101
source: 'Fitted by mtvsim/control/data/fit_planar.py to the 6-DOF model + autopilot
  of vehicle ''remus100'' (REMUS 100 (Prestero 2001 model)) at 3.0 kn, 20 ft, no current:
  equation-error start, then output-error least squares on 60 s position/heading windows.
  Regenerate with: python -m mtvsim.control.data.fit_planar'
generated_utc: '2026-12-15T06:52:48Z'
