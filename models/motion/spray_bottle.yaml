# spray_bottle's stay/bump transition model, fitted by `wrt-drake fit-motion` (see wrt_drake/objects/motion.py)
object: spray_bottle
by: wrt
default:
  p_bump: 0.368139
  sigma_stay: 0.0013923
  sigma_bump: 0.0043152
  metres_per_unit_force: 0.0013349
  radians_per_unit_torque: 0.567077
groups:
  goal:
    p_bump: 0.363831
    sigma_stay: 0.0013437
    sigma_bump: 0.0045403
    metres_per_unit_force: 0.0011966
    radians_per_unit_torque: 0.440579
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
    fitted: 11.9501
    fixed: 11.7513
  gains_fitted: true
  code:
    version: 0.1.0
    commit: 8503817bf8478b8377b2932ac885f22db710a89b
