# power_drill's stay/bump transition model, fitted by `wrt-drake fit-motion` (see wrt_drake/objects/motion.py)
object: power_drill
by: wrt
default:
  p_bump: 0.034819
  sigma_stay: 0.0018652
  sigma_bump: 0.0563146
  metres_per_unit_force: 0.01
  radians_per_unit_torque: 1.0
groups:
  goal:
    p_bump: 0.512967
    sigma_stay: 0.0013959
    sigma_bump: 0.0014923
    metres_per_unit_force: 0.0011196
    radians_per_unit_torque: 1.174134
fit:
  command: wrt-drake fit-motion
  runs:
  - /work/runs/s23_motion
  poses: 'true'
  held_out: 0.3
  seed: 0
  fit_trials: 8
  held_out_trials: 4
  fit_steps: 57
  held_out_steps: 30
  held_out_mean_log_likelihood:
    fitted: 12.9857
    fixed: 12.4719
  gains_fitted: false
  code:
    version: 0.1.0
    commit: 8503817bf8478b8377b2932ac885f22db710a89b
