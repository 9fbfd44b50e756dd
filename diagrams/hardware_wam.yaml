# The WAM with the BarrettHand over LCM: `wrt-drake run` talks to a robot-side bridge (or to
# `wrt-drake sim-driver --scenario diagrams/hardware_wam.yaml` in another terminal) on lcm_url.
# See README, "Hardware station mode (for a lab with a real robot)".
robot: wam
object: power_drill
nominal_pose: {x_m: 0.0, y_m: 0.0, theta_deg: 0.0}
wam_base: [-0.65, -0.2, 0.02]   # the default mount (docs/design.md, "The WAM's mount")
seed: 1
belief: {uncertainty: low}
hardware: true
lcm_url: "udpm://239.255.76.67:7667?ttl=0"
lcm_interface:
  command_period_s: 0.004       # 250 Hz commands
  stale_after_s: 0.1            # a status channel silent for 0.1 s stops the arm and raises
  first_message_timeout_s: 5.0  # wait this long for the robot's first status on every channel
