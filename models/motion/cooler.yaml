# cooler's stay/bump transition model, fitted by `wrt-drake fit-motion` (see wrt_drake/objects/motion.py)
object: cooler
by: wrt
default:
  p_bump: 0.1222
  sigma_stay: 0.0003762
  sigma_bump: 0.0007168
  metres_per_unit_force: 0.0
  radians_per_unit_torque: 1.045915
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
    fitted: 15.8221
    fixed: 13.1975
  gains_fitted: true
  code:
    version: 0.1.0
    commit: 8503817bf8478b8377b2932ac885f22db710a89b
