# tea_box's stay/bump transition model, fitted by `wrt-drake fit-motion` (see wrt_drake/objects/motion.py)
object: tea_box
by: wrt
default:
  p_bump: 0.364041
  sigma_stay: 0.0027701
  sigma_bump: 0.0099958
  metres_per_unit_force: 0.0033227
  radians_per_unit_torque: 0.180293
groups:
  goal:
    p_bump: 0.252455
    sigma_stay: 0.0031719
    sigma_bump: 0.0117661
    metres_per_unit_force: 0.01
    radians_per_unit_torque: 1.0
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
    fitted: 9.403
    fixed: 8.6128
  gains_fitted: true
  code:
    version: 0.1.0
    commit: 97c67630c1c7a075761b598e851e9f973aea149c+dirty
