# cooler's stay/bump transition model, fitted by `wrt-drake fit-motion` (see wrt_drake/objects/motion.py)
object: cooler
by: wrt
default:
  p_bump: 0.121772
  sigma_stay: 0.0003762
  sigma_bump: 0.0007178
  metres_per_unit_force: 0.0
  radians_per_unit_torque: 1.046483
groups:
  goal:
    p_bump: 0.172537
    sigma_stay: 0.0004315
    sigma_bump: 0.0006799
    metres_per_unit_force: 0.0
    radians_per_unit_torque: 1.077063
fit:
  command: wrt-drake fit-motion
  runs:
  - /work/runs/s23_motion
  poses: 'true'
  held_out: 0.3
  seed: 0
  fit_trials: 8
  held_out_trials: 4
  fit_steps: 44
  held_out_steps: 33
  held_out_mean_log_likelihood:
    fitted: 15.8223
    fixed: 13.1974
  gains_fitted: true
  code:
    version: 0.1.0
    commit: 97c67630c1c7a075761b598e851e9f973aea149c+dirty
