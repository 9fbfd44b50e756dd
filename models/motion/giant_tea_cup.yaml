# giant_tea_cup's stay/bump transition model, fitted by `wrt-drake fit-motion` (see wrt_drake/objects/motion.py)
object: giant_tea_cup
by: wrt
default:
  p_bump: 0.264239
  sigma_stay: 0.0013962
  sigma_bump: 0.0054483
  metres_per_unit_force: 0.0014756
  radians_per_unit_torque: 0.968173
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
    fitted: 11.7758
    fixed: 11.6231
  gains_fitted: true
  code:
    version: 0.1.0
    commit: 8503817bf8478b8377b2932ac885f22db710a89b
