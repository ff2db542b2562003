# Planar MPC prediction model; generated, do not edit by hand.
vehicle: mtv
vehicle_label: MTV-class ESTIMATE (scaled REMUS 100; not the real Manta Test Vehicle)
speed_mps: 2.57222
speed_knots: 5.0
max_yaw_rate_rad_s: 0.026179938779914945
dt_s: 0.5
model:
  a_re: 1.4945529513131093
  a_rr: -2.2017779973298444
  a_rv: 0.11566549101332294
  b_r: 1.861392817724653
  a_ve: 1.5188964674392176
  a_vr: 3.7572268979039936
  a_vv: 0.03076264971896114
  b_v: -4.805330621242176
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
  position_rms_m: 0.25451230986578105
  position_max_m: 0.8676459772223991
  heading_rms_rad: 0.001115067847033583
  equation_error_start_position_rms_m: 0.2747095966214519
  windows: 97
  window_s: 60.0
runs:
- maneuver_step_+1.50deg_s
- maneuver_step_-1.50deg_s
- maneuver_step_+0.75deg_s
- maneuver_turn_360
- turn_90
- random_2s
seed: 20260101
source: 'Fitted by tools/fit_planar.py to the 6-DOF model + autopilot
  of vehicle ''mtv'' (MTV-class ESTIMATE (scaled REMUS 100; not the real Manta Test
  Vehicle)) at 5.0 kn, 20 ft, no current: equation-error start, then output-error
  least squares on 60 s position/heading windows. Regenerate with: python tools/fit_planar.py'
generated_utc: '2026-12-15T06:51:42Z'
