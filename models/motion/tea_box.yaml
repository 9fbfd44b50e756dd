# tea_box's stay/bump transition model, fitted by `wrt-drake fit-motion` (see wrt_drake/objects/motion.py)
object: tea_box
by: wrt
default:
  p_bump: 0.367375
  sigma_stay: 0.0027532
  sigma_bump: 0.0098988
  metres_per_unit_force: 0.0039684
  radians_per_unit_torque: 0.004721
groups:
  goal:
    p_bump: 0.252645
    sigma_stay: 0.0031717
    sigma_bump: 0.0117615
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
    fitted: 9.3973
    fixed: 8.613
  gains_fitted: true
  code:
    version: 0.1.0
    commit: 8503817bf8478b8377b2932ac885f22db710a89b
