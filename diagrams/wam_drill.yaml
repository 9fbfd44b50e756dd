# The WAM with the BarrettHand grasps the power drill by its grip, 1 cm and 5 degrees off its estimate.
robot: wam
object: power_drill
nominal_pose: {x_m: 0.0, y_m: 0.0, theta_deg: 0.0}
true_pose: {x_m: 0.01, y_m: 0.0, theta_deg: 5.0}
wam_base: [-0.65, -0.2, 0.02]   # the default mount (docs/design.md, "The WAM's mount")
seed: 1
plant:
  time_step: 0.004
  contact_model: point
