# The default scenario: the floating BarrettHand grasps the soda can at its nominal pose.
# Every key is optional; see wrt_drake/scenario.py for the full schema and units.
robot: floating
object: can
nominal_pose: {x_m: 0.0, y_m: 0.0, theta_deg: 0.0}
seed: 0
plant:
  time_step: 0.004
  contact_model: point
