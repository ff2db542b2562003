# Planar MPC prediction model; generated, do not edit by hand.
vehicle: remus100
vehicle_label: REMUS 100 (Prestero 2001 model)
speed_mps: 2.057776
speed_knots: 4.0
max_yaw_rate_rad_s: 0.06981317007977318
dt_s: 0.5
model:
  a_re: -0.9856138677467098
  a_rr: 1.8991352686105938
  a_rv: 0.004379329212142722
  b_r: -1.3123207944884872
  a_ve: 4385.648871707526
  a_vr: -10286.99446812575
  a_vv: -2.529944981013547
  b_v: 7705.2752219084305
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
  position_rms_m: 0.24275916968830555
  position_max_m: 0.7253382406745601
  heading_rms_rad: 0.0016914174605053194
  equation_error_start_position_rms_m: 0.326089310308969
  windows: 82
  window_s: 60.0
runs:
- maneuver_step_+4.00deg_s
- maneuver_step_-4.00deg_s
- maneuver_step_+2.00deg_s
- maneuver_turn_360
- turn_90
- random_2s
seed: 20260101
source: 'Fitted by tools/fit_planar.py to the 6-DOF model + autopilot
  of vehicle ''remus100'' (REMUS 100 (Prestero 2001 model)) at 4.0 kn, 20 ft, no current:
  equation-error start, then output-error least squares on 60 s position/heading windows.
  Regenerate with: python tools/fit_planar.py'
generated_utc: '2026-12-15T06:56:08Z'
