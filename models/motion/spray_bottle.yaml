# spray_bottle's stay/bump transition model, fitted by `wrt-drake fit-motion` (see wrt_drake/objects/motion.py)
object: spray_bottle
by: wrt
default:
  p_bump: 0.386199
  sigma_stay: 0.0013663
  sigma_bump: 0.0040738
  metres_per_unit_force: 0.0012793
  radians_per_unit_torque: 0.704296
groups:
  goal:
    p_bump: 0.380061
    sigma_stay: 0.0013192
    sigma_bump: 0.004255
    metres_per_unit_force: 0.0011424
    radians_per_unit_torque: 0.653539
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
    fitted: 11.9546
    fixed: 11.7513
  gains_fitted: true
  code:
    version: 0.1.0
    commit: 97c67630c1c7a075761b598e851e9f973aea149c+dirty
