# giant_tea_cup's stay/bump transition model, fitted by `wrt-drake fit-motion` (see wrt_drake/objects/motion.py)
object: giant_tea_cup
by: wrt
default:
  p_bump: 0.273642
  sigma_stay: 0.0013781
  sigma_bump: 0.0052292
  metres_per_unit_force: 0.0013321
  radians_per_unit_torque: 0.778265
fit:
  command: wrt-drake fit-motion
  runs:
  - /work/runs/s23_motion
  poses: 'true'
  held_out: 0.3
  seed: 0
  fit_trials: 8
  held_out_trials: 4
  fit_steps: 49
  held_out_steps: 32
  held_out_mean_log_likelihood:
    fitted: 11.6796
    fixed: 11.5623
  gains_fitted: true
  code:
    version: 0.1.0
    commit: 97c67630c1c7a075761b598e851e9f973aea149c+dirty
