# The floating hand grasps the long box, simulated with hydroelastic contact (point contact where a
# geometry has no hydroelastic representation).
robot: floating
object: box
true_pose: {x_m: 0.0, y_m: 0.01, theta_deg: 0.0}
plant:
  time_step: 0.004
  contact_model: hydroelastic_with_fallback
