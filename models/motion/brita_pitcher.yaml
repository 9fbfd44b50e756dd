# brita_pitcher's stay/bump transition model, fitted by `wrt-drake fit-motion` (see wrt_drake/objects/motion.py)
object: brita_pitcher
by: wrt
default:
  p_bump: 0.244755
  sigma_stay: 0.000822
  sigma_bump: 0.0021553
  metres_per_unit_force: 0.0015512
  radians_per_unit_torque: 0.02004
groups:
  goal:
    p_bump: 0.721686
    sigma_stay: 0.0008374
    sigma_bump: 0.0008374
    metres_per_unit_force: 0.0007769
    radians_per_unit_torque: 0.166484
fit:
  command: wrt-drake fit-motion
  runs:
  - /work/runs/s23_motion
  poses: 'true'
  held_out: 0.3
  seed: 0
  fit_trials: 8
  held_out_trials: 4
  fit_steps: 72
  held_out_steps: 36
  held_out_mean_log_likelihood:
    fitted: 14.8449
    fixed: 12.9892
  gains_fitted: true
  code:
    version: 0.1.0
    commit: 8503817bf8478b8377b2932ac885f22db710a89b
