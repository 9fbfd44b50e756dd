"""Meshcat: the replay of an episode holds the object, the MAP ghost, the belief cloud and the contacts; the
measured-robot view follows the station; the diagram command draws the wiring.

The replay is inspected as Meshcat received it: ``StaticHtml()`` embeds every command (set_object,
set_transform, set_property, set_animation) as base64 msgpack, decoded here.
"""

import re
import string

import numpy as np
import pytest
from meshcat_replay import last_transform, objects, replay_commands, tracks, typed_array, value_at

from wrt_drake.app.meshcat_output import save_replay, start_meshcat
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems import belief_visualizer as bv
from wrt_drake.systems.closed_loop import run_episode
from wrt_drake.systems.stroke_text import supported, text_segments

pytestmark = pytest.mark.xdist_group("belief_meshcat")


@pytest.fixture(scope="module")
def recorded_episode(tmp_path_factory):
    """RRG-Goal on the can at high uncertainty (seed 0: it probes before it grasps), recorded and saved."""
    meshcat = start_meshcat()
    holder = {}

    def prepare(runner):
        holder["runner"] = runner
        runner.visualizer.StartRecording()

    scenario = scenario_from_dict({"robot": "floating", "object": "can", "seed": 0,
                                   "belief": {"uncertainty": "high"}})
    episode = run_episode(scenario, "rrg-goal", target_success=0.9, meshcat=meshcat, prepare=prepare)
    runner = holder["runner"]
    path = tmp_path_factory.mktemp("replay") / "episode.html"
    save_replay(meshcat, runner.visualizer, path, runner.diagram, runner.context)
    html = path.read_text()
    visualizer = runner.diagram.GetSubsystemByName("belief_visualizer")
    return episode, runner, visualizer, replay_commands(html), html


@pytest.mark.slow
def test_the_replay_holds_the_robot_the_object_and_the_ghost_at_the_map_pose(recorded_episode):
    episode, runner, _, commands, html = recorded_episode
    assert episode.actions >= 2 and episode.status == "grasped"
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:500].lower()
    objs = objects(commands)
    # The robot and the object at its true pose, from Drake's MeshcatVisualizer.
    assert any(p.startswith("/drake/visualizer/can/object") for p in objs)
    assert any(p.startswith("/drake/visualizer/bhand/bhand_palm") for p in objs)
    # The ghost: the estimator's mesh of the can, translucent.
    ghost = objs["/wrt/map_ghost"]
    material = ghost["materials"][0]
    assert material["transparent"] and 0.0 < material["opacity"] < 1.0
    vertices = typed_array(ghost["geometries"][0]["data"]["attributes"]["position"]["array"]).reshape(-1, 3)
    mesh = runner.station.object_geometry.mesh
    assert len(vertices) == len(mesh.vertices)
    np.testing.assert_allclose(vertices, mesh.vertices, atol=1e-6)
    # It ends at the final belief's MAP pose, live and in the recording.
    X_WO_map = episode.final_belief.X_WO_map()
    np.testing.assert_allclose(last_transform(commands, "/wrt/map_ghost"), X_WO_map, atol=1e-6)
    keys = tracks(commands)[("/wrt/map_ghost", ".position")]
    np.testing.assert_allclose(keys[-1][1], X_WO_map[:3, 3], atol=1e-6)
    # ... and it moved: the prior's MAP pose (the nominal pose) was where it started.
    np.testing.assert_allclose(keys[0][1], [0.0, 0.0, 0.0], atol=1e-9)
    assert np.linalg.norm(np.asarray(keys[-1][1])[:2]) > 1e-3


@pytest.mark.slow
def test_one_belief_cloud_per_update_each_shown_while_it_is_current(recorded_episode):
    episode, runner, visualizer, commands, _ = recorded_episode
    estimator = runner.diagram.GetSubsystemByName("belief_estimator")
    updates = len(estimator.memory(estimator.GetMyContextFromRoot(runner.context)).history)
    # Every probe was folded in before the next decision; the final grasp's result may or may not have been
    # by the time the episode stopped.
    assert episode.actions - 1 <= updates <= episode.actions and updates >= 1
    objs = objects(commands)
    clouds = sorted(p for p in objs if re.fullmatch(r"/wrt/belief/update_\d+/heads", p))
    assert clouds == [f"/wrt/belief/update_{n}/heads" for n in range(updates + 1)]
    for n in range(updates + 1):
        assert objs[f"/wrt/belief/update_{n}/heads"]["object"]["type"] == "Points"
        assert objs[f"/wrt/belief/update_{n}/ticks"]["object"]["type"] == "LineSegments"
    anim = tracks(commands)
    visibility = [anim[(f"/wrt/belief/update_{n}", ".visible")] for n in range(updates + 1)]
    frames = sorted({t for keys in visibility for t, _ in keys})
    for frame in frames:    # exactly one belief visible at every keyed frame of the replay
        assert sum(value_at(keys, frame) for keys in visibility) == 1, frame
    # They appear in order: update n is first shown after update n - 1.
    first_shown = [min(t for t, v in keys if v) for keys in visibility]
    assert first_shown == sorted(first_shown) and len(set(first_shown)) == len(first_shown)


@pytest.mark.slow
def test_the_cloud_shows_the_most_probable_cells_coloured_by_probability(recorded_episode):
    episode, _, visualizer, commands, _ = recorded_episode
    belief = episode.final_belief
    objs = objects(commands)
    last = max(int(m.group(1)) for p in objs if (m := re.fullmatch(r"/wrt/belief/update_(\d+)/heads", p)))
    attributes = objs[f"/wrt/belief/update_{last}/heads"]["geometries"][0]["data"]["attributes"]
    points = typed_array(attributes["position"]["array"]).reshape(-1, 3).astype(float)
    colours = typed_array(attributes["color"]["array"]).reshape(-1, 3).astype(float)

    # Independently: the 400 most probable cells within 4 decades of the best, their tick heads.
    p = belief.p.ravel()
    order = np.argsort(-p, kind="stable")
    chosen = order[p[order] >= p.max() * 1e-4][:400]
    assert len(points) == len(chosen) >= 1
    W = belief.grid.poses().reshape(-1, 3)[chosen]
    r, z = visualizer.tick_length, visualizer.cloud_z
    expected = np.column_stack([W[:, 0] + r * np.cos(W[:, 2]), W[:, 1] + r * np.sin(W[:, 2]), np.full(len(W), z)])
    np.testing.assert_allclose(points, expected, atol=1e-6)
    # The most probable cell (the MAP) gets the top colour; colour rises with log-probability.
    np.testing.assert_allclose(colours[0], bv.COLOUR_ANCHORS[-1], atol=1 / 255 + 1e-6)
    s = np.clip(1 + np.log10(p[chosen] / p.max()) / 4, 0, 1)
    expected_colours = np.array([np.interp(s, [0, 0.5, 1], bv.COLOUR_ANCHORS[:, c]) for c in range(3)]).T
    np.testing.assert_allclose(colours, expected_colours, atol=1 / 255 + 1e-6)
    brightness = colours.sum(axis=1)   # the map's anchors brighten monotonically: violet < teal < yellow
    assert np.all(np.diff(brightness) <= 1 / 255 * 3 + 1e-6)


@pytest.mark.slow
def test_the_contacts_of_the_last_action_are_arrows_at_the_sensed_points(recorded_episode):
    episode, _, _, commands, _ = recorded_episode
    objs = objects(commands)
    final = episode.final_run
    contacts = [(aspect.name, c) for aspect in final.observation.aspects for c in aspect.contacts]
    assert contacts, "the final grasp felt the can"
    action = episode.steps[-1].step
    for aspect, contact in contacts:
        arrow = f"/wrt/contacts/action_{action}/{aspect}_{contact.sensor}"
        assert objs[arrow + "/head"]["object"]["type"] == "Mesh"
        assert objs[arrow + "/shaft"]["object"]["type"] == "Mesh"
        X_head = last_transform(commands, arrow + "/head")
        np.testing.assert_allclose(X_head[:3, 3], contact.p_W, atol=1e-9)        # the tip at the contact
        np.testing.assert_allclose(X_head[:3, 2], contact.n_W / np.linalg.norm(contact.n_W), atol=1e-9)
        X_shaft = last_transform(commands, arrow + "/shaft")
        length = bv.arrow_length(contact.force)
        np.testing.assert_allclose(np.linalg.norm(X_shaft[:3, 3] - contact.p_W),
                                   bv.ARROW_HEAD_M + (length - bv.ARROW_HEAD_M) / 2, atol=1e-9)
    drawn = {p.rsplit("/", 1)[0] for p in objs if p.startswith(f"/wrt/contacts/action_{action}/")}
    assert len(drawn) == len(contacts)
    # Every action's contacts were drawn, however soon the next action started.
    groups = {p.split("/")[3] for p in objs if p.startswith("/wrt/contacts/action_")}
    assert groups == {f"action_{step.step}" for step in episode.steps}
    # Earlier actions' arrows are hidden once the last action's are shown.
    anim = tracks(commands)
    end = max(t for keys in anim.values() for t, _ in keys)
    assert value_at(anim[(f"/wrt/contacts/action_{action}", ".visible")], end) is True
    for earlier in range(action):
        key = (f"/wrt/contacts/action_{earlier}", ".visible")
        if key in anim:
            assert value_at(anim[key], end) is False


@pytest.mark.slow
def test_the_text_shows_the_risk_and_the_action_count(recorded_episode):
    episode, runner, visualizer, commands, _ = recorded_episode
    texts = [p for p in objects(commands) if re.fullmatch(r"/wrt/text/\d+", p)]
    assert len(texts) >= episode.actions          # a new text at least at every decision
    # What the visualiser's inputs said when the episode ended: the final decision, its risk, the count.
    context = visualizer.GetMyContextFromRoot(runner.context)
    log = visualizer.GetInputPort("log").Eval(context)
    updates = int(visualizer.GetInputPort("updated_through").Eval(context)[0]) + 1
    lines = bv.status_lines(log, updates, visualizer.GetInputPort("belief").Eval(context))
    step = episode.steps[-1]
    assert lines[0] == f"ACTION {episode.actions}: {step.wrt} (GRASP)"
    assert lines[1] == f"RISK {step.risk:.3f}" and step.risk < 0.1
    # The last text drawn is exactly those lines.
    start, end = text_segments(lines, 0.025)
    last = max(texts, key=lambda p: int(p.rsplit("/", 1)[1]))
    drawn = typed_array(objects(commands)[last]["geometries"][0]["data"]["attributes"]["position"]["array"])
    X_WT = np.eye(4)
    X_WT[:3, :3] = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]
    X_WT[:3, 3] = [0.0, -0.3, 0.65]
    expected = np.stack([X_WT[:3, :3] @ start + X_WT[:3, 3:], X_WT[:3, :3] @ end + X_WT[:3, 3:]], axis=1)
    np.testing.assert_allclose(drawn.reshape(-1, 2, 3), expected.transpose(2, 1, 0), atol=1e-6)


def test_stroke_text_covers_names_and_numbers():
    for char in string.ascii_letters + string.digits + " ._:-+=/()#%":
        assert supported(char), char
    start, end = text_segments(["H"], height=0.04)
    assert start.shape == (3, 3)                      # two uprights and the bar
    assert np.isclose(np.max(np.r_[start[1], end[1]]), 0.04) and np.isclose(np.min(np.r_[start[1], end[1]]), 0.0)
    two_lines, _ = text_segments(["A", "A"], height=0.04)
    assert np.isclose(two_lines[1].min(), -0.06)       # the second line's baseline 1.5 cap heights down


@pytest.mark.parametrize("robot", ["floating", "wam"])
def test_the_measured_robot_view_follows_the_station(robot):
    from wrt_drake.systems.station_runner import StationRunner
    from wrt_drake.systems.executor import RequestSource
    from wrt_drake.systems.measured_robot_view import add_measured_robot_view

    meshcat = start_meshcat()
    views = {}

    def controller(builder, station, executor):
        views["view"] = add_measured_robot_view(builder, station.scenario,
                                                station.diagram.GetOutputPort("arm.state_measured"),
                                                station.diagram.GetOutputPort("hand.state_measured"), meshcat)
        return builder.AddNamedSystem("request", RequestSource())

    scenario = scenario_from_dict({"robot": robot, "object": "can", "seed": 0})
    runner = StationRunner(scenario, controller=controller)
    view = views["view"]
    np.testing.assert_allclose(view.palm_pose(runner.context), runner.X_WH(), atol=1e-9)
    run = runner.execute(runner.station.goal_wrt(), runner.station.X_WO_nominal, lift=False)
    assert run.status == "done"
    X_WH = runner.X_WH()
    X_WH_start = runner.station.kinematics.hand_pose(runner.station.kinematics.q_start)
    assert np.linalg.norm(X_WH[:3, 3] - X_WH_start[:3, 3]) > 0.05      # the hand went down to the can
    np.testing.assert_allclose(view.palm_pose(runner.context), X_WH, atol=1e-9)
    # The fingers too: every hand body of the view where the station's plant has it.
    plant, view_plant = runner.station.plant, view.plant
    view_context = view_plant.CreateDefaultContext()
    view_plant.SetPositions(view_context, view.to_positions.get_output_port().Eval(
        view.to_positions.GetMyContextFromRoot(runner.context)))
    for name in ("f1_tip_link", "f2_tip_link", "f3_tip_link", "f1_inner_link"):
        X_sim = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(runner.context),
                                          plant.GetBodyByName(name)).GetAsMatrix4()
        X_view = view_plant.EvalBodyPoseInWorld(view_context, view_plant.GetBodyByName(name)).GetAsMatrix4()
        np.testing.assert_allclose(X_view, X_sim, atol=1e-9)
    assert meshcat.HasPath("/drake/measured/bhand/bhand_palm")


# ------------------------------------------------------------------------------------------------ diagram
EXPECTED_WIRES = {
    (("executor", "arm.position"), ("station", "arm.position")),
    (("executor", "hand.position"), ("station", "hand.position")),
    (("station", "arm.state_measured"), ("executor", "arm.state_measured")),
    (("station", "hand.state_measured"), ("executor", "hand.state_measured")),
    (("station", "tactile"), ("executor", "tactile")),
    (("decision_procedure", "request"), ("executor", "request")),
    (("executor", "result"), ("belief_estimator", "result")),
    (("executor", "result"), ("decision_procedure", "result")),
    (("belief_estimator", "belief"), ("decision_procedure", "belief")),
    (("belief_estimator", "updated_through"), ("decision_procedure", "updated_through")),
}


def dot_wires(dot: str) -> set:
    """((source system, output port), (destination system, input port)) for every edge of Drake's DOT."""
    names, ports = {}, {}
    for node, body in re.findall(r"(s\d+) \[shape=none, border=0, label=<(.*?)>\];", dot, flags=re.S):
        names[node] = re.search(r"name=([^<\n]+)", body).group(1).strip()
        for port, label in re.findall(r'<TD PORT="([uy]\d+)"[^>]*>([^<]*)</TD>', body):
            ports[(node, port)] = label
    wires = set()
    for src, out, dst, inp in re.findall(r"(s\d+):(y\d+):e -> (s\d+):(u\d+):w", dot):
        wires.add(((names[src], ports[(src, out)]), (names[dst], ports[(dst, inp)])))
    return wires


def test_the_diagram_command_draws_the_systems_and_their_wiring(tmp_path, capsys):
    from wrt_drake.cli import main as cli_main

    dot_path, svg_path = tmp_path / "episode.dot", tmp_path / "episode.svg"
    assert cli_main(["diagram", "--scenario", "floating_can.yaml", "--out", str(dot_path)]) == 0
    dot = dot_path.read_text()
    assert dot.startswith("digraph")
    assert dot_wires(dot) == EXPECTED_WIRES            # exactly the closed loop's connections
    assert cli_main(["diagram", "--scenario", "floating_can.yaml", "--out", str(svg_path)]) == 0
    svg = svg_path.read_text()
    assert "<svg" in svg[:1000] and svg.rstrip().endswith("</svg>")
    for name in ("station", "executor", "belief_estimator", "decision_procedure"):
        assert f"name={name}" in svg
    assert svg.count('class="edge"') == len(EXPECTED_WIRES)


def test_the_diagram_with_visualizers_wires_the_belief_visualizer(tmp_path):
    from wrt_drake.app.diagram_cmd import episode_graphviz

    wires = dot_wires(episode_graphviz(scenario_from_dict({"object": "box"}), visualizers=True))
    assert EXPECTED_WIRES < wires
    for source, port in (("belief_estimator", "belief"), ("belief_estimator", "X_WO_map"),
                         ("belief_estimator", "updated_through"), ("executor", "result"),
                         ("decision_procedure", "log")):
        assert ((source, port), ("belief_visualizer", port)) in wires


def test_the_diagram_command_explains_what_it_cannot_do(tmp_path, monkeypatch, capsys):
    from wrt_drake.app import diagram_cmd
    from wrt_drake.cli import main as cli_main

    assert cli_main(["diagram", "--out", str(tmp_path / "x.pdf")]) == 2
    assert "unknown picture format '.pdf'" in capsys.readouterr().err
    monkeypatch.setattr(diagram_cmd, "graphviz_program", lambda: None)
    assert cli_main(["diagram", "--out", str(tmp_path / "x.svg")]) == 2
    err = capsys.readouterr().err
    assert "pip install graphviz-pure" in err and "--out FILE.dot" in err
    assert not (tmp_path / "x.svg").exists()
    assert cli_main(["diagram", "--out", str(tmp_path / "x.dot")]) == 0     # the text needs no renderer


def test_a_station_without_a_scene_graph_is_shown_by_its_measured_robot(tmp_path):
    """A hardware-like station (only the port contract, no query_object): the closed loop's Meshcat views add
    the measured-robot view beside the belief visualiser, and both draw."""
    from types import SimpleNamespace

    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from wrt_drake.belief.estimator import StateEstimator
    from wrt_drake.belief.grid import initial_belief
    from wrt_drake.systems.belief_estimator import BeliefEstimatorSystem
    from wrt_drake.systems.closed_loop import add_meshcat_views, make_procedure
    from wrt_drake.systems.decision import DecisionProcedureSystem
    from wrt_drake.systems.executor import WrtExecutor
    from wrt_drake.systems.station import build_station

    scenario = scenario_from_dict({"robot": "floating", "object": "can", "seed": 0})
    sim = build_station(scenario)
    inner = DiagramBuilder()
    station = inner.AddSystem(sim.diagram)
    for name in ("arm.position", "hand.position"):
        inner.ExportInput(station.GetInputPort(name), name)
    for name in ("arm.state_measured", "hand.state_measured", "tactile"):
        inner.ExportOutput(station.GetOutputPort(name), name)
    hardware_like = inner.Build()
    assert not hardware_like.HasOutputPort("query_object")

    builder = DiagramBuilder()
    builder.AddNamedSystem("station", hardware_like)
    executor = builder.AddNamedSystem("executor", WrtExecutor(sim.kinematics, scenario.execution))
    prior = initial_belief(scenario.nominal_pose.as_vector(), scenario.belief.sigma(), scenario.belief.shape,
                           scenario.belief.num_sigma)
    est = builder.AddNamedSystem("belief_estimator", BeliefEstimatorSystem(
        StateEstimator.for_object(sim.object_geometry), prior))
    dec = builder.AddNamedSystem("decision_procedure", DecisionProcedureSystem(
        make_procedure("open-loop", sim.object_spec, 0.9), prior))
    for src, dst, port in ((executor, hardware_like, "arm.position"), (executor, hardware_like, "hand.position"),
                           (hardware_like, executor, "arm.state_measured"),
                           (hardware_like, executor, "hand.state_measured"), (hardware_like, executor, "tactile")):
        builder.Connect(src.GetOutputPort(port), dst.GetInputPort(port))
    builder.Connect(dec.GetOutputPort("request"), executor.GetInputPort("request"))
    builder.Connect(executor.GetOutputPort("result"), est.GetInputPort("result"))
    builder.Connect(executor.GetOutputPort("result"), dec.GetInputPort("result"))
    builder.Connect(est.GetOutputPort("belief"), dec.GetInputPort("belief"))
    builder.Connect(est.GetOutputPort("updated_through"), dec.GetInputPort("updated_through"))
    meshcat = start_meshcat()
    station_view = SimpleNamespace(diagram=hardware_like, has_scene_graph=False)    # what the views ask of a station
    views = add_meshcat_views(builder, station_view, executor, est, dec, meshcat, prior, sim.object_geometry,
                              scenario)
    assert set(views) == {"belief_visualizer", "measured_robot_view"}
    diagram = builder.Build()
    simulator = Simulator(diagram)
    sim.initialize(sim.diagram.GetMyMutableContextFromRoot(simulator.get_mutable_context()))
    views["measured_robot_view"].visualizer.StartRecording()
    simulator.AdvanceTo(0.5)
    path = tmp_path / "hardware_like.html"
    save_replay(meshcat, views["measured_robot_view"].visualizer, path, diagram, simulator.get_context())
    drawn = objects(replay_commands(path.read_text()))
    assert any(p.startswith("/drake/measured/bhand/bhand_palm") for p in drawn)
    assert not any(p.startswith("/drake/visualizer/") for p in drawn)         # no ground truth to show
    assert "/wrt/map_ghost" in drawn and "/wrt/belief/update_0/heads" in drawn
    # The measured palm is where the simulated station's plant has it.
    plant_context = sim.plant.GetMyContextFromRoot(simulator.get_context())
    X_WP = sim.plant.EvalBodyPoseInWorld(plant_context, sim.plant.GetBodyByName("bhand_palm")).GetAsMatrix4()
    np.testing.assert_allclose(views["measured_robot_view"].palm_pose(simulator.get_context()), X_WP, atol=1e-9)
