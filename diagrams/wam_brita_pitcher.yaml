# The WAM grasps the Brita pitcher by its handle, the paper's re-orientation case: the pitcher is turned
# -50 deg, its handle away from the arm, where the goal WRT is out of reach (wrt-drake reach --object
# brita_pitcher); RRG-Info grasps it from above, turns it back, then grasps the handle.
robot: wam
object: brita_pitcher
nominal_pose: {x_m: 0.0, y_m: 0.0, theta_deg: 0.0}
true_pose: {x_m: 0.0, y_m: 0.0, theta_deg: -50.0}
wam_base: [-0.65, -0.2, 0.02]   # the default mount (docs/design.md, "The WAM's mount")
belief: {uncertainty: high}
seed: 1
plant:
  time_step: 0.004
  contact_model: point
