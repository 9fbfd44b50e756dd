"""``wrt-drake simulate``: the goal WRT once, or a whole episode of a decision procedure, on the simulated station."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from wrt_drake import poses
from wrt_drake.scenario import Scenario


def run_summary(scenario: Scenario, run, wall_time_s: float) -> dict:
    """The JSON summary of one simulated goal-WRT execution."""
    observation = run.observation
    contacts = {}
    if observation is not None:
        for aspect in observation.aspects:
            for contact in aspect.contacts:
                contacts[contact.sensor] = contact.to_dict() | {"aspect": aspect.name}
    true_pose = scenario.true_planar_pose()
    return {
        "success": bool(run.success),
        "status": run.status,
        "message": run.message,
        "robot": scenario.robot,
        "object": scenario.object if scenario.object_file is None else str(scenario.object_file),
        "actions": 1,
        "in_goal_region": bool(run.in_goal_region),
        "lifted": bool(run.lifted),
        "grasp_error": None if run.grasp_error is None else run.grasp_error.to_dict(),
        "contacts": contacts,
        "nominal_pose": {"x_m": scenario.nominal_pose.x_m, "y_m": scenario.nominal_pose.y_m,
                         "theta_deg": scenario.nominal_pose.theta_deg},
        "true_pose": {"x_m": float(true_pose[0]), "y_m": float(true_pose[1]),
                      "theta_deg": float(np.rad2deg(true_pose[2]))},
        "final_object_pose": dict(zip(("x_m", "y_m", "theta_deg"),
                                      map(float, poses.planar_pose_from_matrix(run.X_WO_after) * [1, 1, 180 / np.pi]))),
        "seed": scenario.seed,
        "sim_time_s": run.sim_time_s,
        "wall_time_s": wall_time_s,
    }


def print_steps(summary: dict, out=None):
    out = out or sys.stdout
    print(f"{summary['policy']}: {summary['actions']} action(s), {summary['status']}", file=out)
    for step in summary["steps"]:
        x, y, theta = step["map_pose"]
        kind = "final grasp" if step["final"] else "probe"
        print(f"  {step['step'] + 1:>2}. {step['wrt']:<10} {kind:<11} risk {step['risk']:.3f}  at MAP "
              f"x={x:+.3f} y={y:+.3f} theta={np.rad2deg(theta):+.1f} deg  ({step['reason']})", file=out)


def print_human(summary: dict, out=None):
    out = out or sys.stdout
    verdict = "SUCCESS" if summary["success"] else "FAILURE"
    tp = summary["true_pose"]
    what = "final grasp" if summary.get("policy") else "goal WRT"
    print(f"{verdict}: {what} on the {summary['object']} with the {summary['robot']} robot "
          f"(true pose x={tp['x_m']:+.3f} m, y={tp['y_m']:+.3f} m, theta={tp['theta_deg']:+.1f} deg)", file=out)
    if summary["message"]:
        print(f"  {summary['message']}", file=out)
    error = summary["grasp_error"]
    if error:
        print(f"  grasp error: dx={error['dx'] * 100:+.1f} cm, dy={error['dy'] * 100:+.1f} cm, "
              f"dtheta={np.rad2deg(error['dtheta']):+.1f} deg; in goal region: {summary['in_goal_region']}; "
              f"held when lifted: {summary['lifted']}", file=out)
    if summary["contacts"]:
        print("  contacts felt:", file=out)
        for sensor, contact in summary["contacts"].items():
            force = "" if contact["force"] is None else f", {contact['force']:.1f} N"
            p = ", ".join(f"{v:+.3f}" for v in contact["p_W"])
            print(f"    {sensor:<12} ({contact['aspect']} motion) at [{p}] m{force}", file=out)
    else:
        print("  no contacts felt", file=out)
    print(f"  {summary['sim_time_s']:.2f} s simulated in {summary['wall_time_s']:.2f} s wall time", file=out)


def episode_summary(scenario: Scenario, episode, wall_time_s: float) -> dict:
    """The JSON summary of a closed-loop episode: the single-WRT summary of its final grasp, plus every step."""
    final = episode.final_run
    summary = run_summary(scenario, final, wall_time_s) if final is not None else {
        "success": False, "robot": scenario.robot, "contacts": {}, "grasp_error": None,
        "in_goal_region": False, "lifted": False, "seed": scenario.seed, "wall_time_s": wall_time_s,
        "true_pose": dict(zip(("x_m", "y_m", "theta_deg"), map(float, scenario.true_planar_pose() * [1, 1, 180 / np.pi]))),
        "message": "; ".join(episode.notes), "sim_time_s": 0.0, "object": scenario.object}
    summary.update(policy=episode.policy, status=episode.status, actions=episode.actions,
                   success=bool(episode.success), steps=[step.to_record() for step in episode.steps],
                   notes=episode.notes,
                   final_object_pose=dict(zip(("x_m", "y_m", "theta_deg"),
                                              map(float, episode.true_pose_final * [1, 1, 180 / np.pi]))),
                   final_map_pose=[float(v) for v in episode.final_belief.map_pose()])
    return summary


def _serve_until_enter(meshcat):
    if sys.stdin.isatty():
        try:
            input(f"Meshcat still serving at {meshcat.web_url()}; press Enter to exit. ")
        except (EOFError, KeyboardInterrupt):
            pass


def main(args) -> int:
    from wrt_drake.app.scenario_options import scenario_from_args
    from wrt_drake.systems.station_runner import StationRunner

    scenario = scenario_from_args(args)
    if scenario.hardware:
        print("wrt-drake simulate: error: the scenario says hardware: true; simulate runs the simulated station "
              "(use `wrt-drake run` for the hardware interface)", file=sys.stderr)
        return 2
    meshcat = None
    if args.meshcat or args.html:
        from wrt_drake.app.meshcat_output import start_meshcat
        meshcat = start_meshcat(scenario)    # the camera framed on the table and the object
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)

    def prepare(runner):
        if args.meshcat:
            runner.simulator.set_target_realtime_rate(1.0)   # watchable live
        if runner.visualizer is not None and args.html:
            runner.visualizer.StartRecording()

    start = time.perf_counter()
    if args.policy:
        from wrt_drake.systems.closed_loop import run_episode
        episode, holder = None, {}
        episode = run_episode(scenario, args.policy, target_success=args.target_success, meshcat=meshcat,
                              depth=args.depth,
                              prepare=lambda runner: (holder.update(runner=runner), prepare(runner)))
        runner = holder["runner"]
        summary = episode_summary(runner.scenario, episode, time.perf_counter() - start)
    else:
        runner = StationRunner(scenario, meshcat=meshcat)
        prepare(runner)
        run = runner.execute(runner.station.goal_wrt(), runner.station.X_WO_nominal, lift=True)
        summary = run_summary(scenario, run, time.perf_counter() - start)
    if args.html:
        from wrt_drake.app.meshcat_output import save_replay
        summary["html"] = str(save_replay(meshcat, runner.visualizer, Path(args.html), runner.diagram,
                                          runner.context))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        if args.policy:
            print_steps(summary)
        print_human(summary)
        if args.html:
            print(f"  replay saved to {summary['html']}")
    if args.meshcat:
        _serve_until_enter(meshcat)
    return 0 if summary["success"] else 1
