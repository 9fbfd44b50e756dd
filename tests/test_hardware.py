"""The LCM hardware station: loopback equals the direct simulation; the safety filter; channels in docs/hardware.md.

Every test uses a real in-process ``memq://`` bus (never a network URL) and fixed seeds.
"""

from pathlib import Path

import numpy as np
import pytest
from drake import lcmt_iiwa_command
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from wrt_drake import poses
from wrt_drake.hardware import channels as ch
from wrt_drake.hardware import loopback
from wrt_drake.hardware.channels import HardwareFault
from wrt_drake.hardware.interface import build_hardware_station, shared_lcm
from wrt_drake.hardware.safety import arm_limits
from wrt_drake.robot import hand_layout
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.closed_loop import run_episode
from wrt_drake.systems.station_runner import StationRunner
from wrt_drake.systems.executor import ActionRequest
from wrt_drake.systems.station import make_kinematics

HARDWARE_DOC = Path(__file__).resolve().parents[1] / "docs" / "hardware.md"


def _scenario(**changes):
    data = {"robot": "floating", "object": "can", "seed": 1, "belief": {"uncertainty": "low"}}
    data.update(changes)
    return scenario_from_dict(data)


def _record(lcm, channel_name):
    """Every message published on ``channel_name`` (decoded), in order."""
    messages = []
    lcm.Subscribe(channel_name, lambda data: messages.append(lcmt_iiwa_command.decode(data)))
    return messages


def _publish_status(lcm, utime, arm_q, hand_q=np.zeros(8), skip=(), nan=None):
    """A fake robot's status on every status channel (``skip``: channels left silent; ``nan``: (channel,
    field, index) set to NaN)."""
    arm_q, hand_q = np.array(arm_q, dtype=float), np.array(hand_q, dtype=float)
    arm_v, hand_v = np.zeros_like(arm_q), np.zeros_like(hand_q)
    if nan and nan[0] == ch.ARM_STATUS:
        arm_q[nan[2]] = np.nan
    messages = {ch.ARM_STATUS: ch.encode_joint_status(utime, arm_q, arm_v, arm_q),
                ch.HAND_STATUS: ch.encode_joint_status(utime, hand_q, hand_v, hand_q),
                ch.CONTACTS: ch.encode_contacts(utime, ch.decode_contacts(ch.encode_contacts(0, _empty_frame())))}
    for name in ch.FINGERTIP_FT:
        force = np.zeros(3)
        if nan and nan[0] == name:
            force[nan[2]] = np.nan
        messages[name] = ch.encode_wrench(utime, force, np.zeros(3))
    for name, message in messages.items():
        if name not in skip:
            lcm.Publish(name, message.encode())


def _empty_frame():
    from wrt_drake.task.observation import TactileFrame
    return TactileFrame(time=0.0, contacts=(), finger_of=dict(ch.FINGER_OF))


# ------------------------------------------------------------------------------------ loopback episodes
@pytest.mark.slow
def test_the_loopback_episode_equals_the_direct_simulation():
    scenario = _scenario()
    direct = run_episode(scenario, "rrg-goal")
    bus = loopback.Loopback("memq://test_loopback_episode")
    commands = _record(bus.lcm, ch.ARM_COMMAND)
    hardware = run_episode(scenario.with_changes(hardware=True, lcm_url=bus.url), "rrg-goal", make_station=bus.station)
    assert len(bus.drivers) == 1                                    # the simulated robot the station was given
    assert direct.status == hardware.status == "grasped" and direct.success and hardware.success
    assert [(s.wrt, s.final, s.risk, s.map_pose) for s in hardware.steps] == \
        [(s.wrt, s.final, s.risk, s.map_pose) for s in direct.steps]
    # The true poses around every action, recorded from the simulated robot behind the bus, are the direct ones.
    assert [(s.true_pose_before, s.true_pose_after) for s in hardware.steps] == \
        [(s.true_pose_before, s.true_pose_after) for s in direct.steps]
    assert len(direct.steps) >= 2                                   # the prior made it probe before grasping
    assert hardware.final_run.grasp_error == direct.final_run.grasp_error
    np.testing.assert_array_equal(hardware.final_belief.p, direct.final_belief.p)
    np.testing.assert_array_equal(hardware.true_pose_final, direct.true_pose_final)
    # The controller really commanded the robot over the bus, and every command respected the limits.
    limits = arm_limits("floating")
    q = np.array([m.joint_position for m in commands])
    assert len(q) > 1000 and np.all(q >= limits.lower) and np.all(q <= limits.upper)
    assert np.ptp(q[:, 2]) > 0.2                                    # it moved down to the can and lifted it


@pytest.mark.slow
def test_a_wam_grasp_over_the_loopback_equals_the_direct_simulation():
    scenario = scenario_from_dict({"robot": "wam", "object": "can", "seed": 2,
                                   "true_pose": {"x_m": 0.01, "y_m": -0.005, "theta_deg": 0.0}})
    direct_runner = StationRunner(scenario)
    direct = direct_runner.execute(direct_runner.station.goal_wrt(), direct_runner.station.X_WO_nominal, lift=True)
    bus = loopback.Loopback("memq://test_loopback_wam")
    hardware_scenario = scenario.with_changes(hardware=True, lcm_url=bus.url)
    runner = StationRunner(hardware_scenario, station=bus.station(hardware_scenario))
    hardware = runner.execute(runner.station.goal_wrt(), runner.station.X_WO_nominal, lift=True)
    assert direct.success and hardware.success
    assert hardware.grasp_error == direct.grasp_error
    for a, b in zip(direct.observation.aspects, hardware.observation.aspects):
        assert [c.sensor for c in a.contacts] == [c.sensor for c in b.contacts]
        for ca, cb in zip(a.contacts, b.contacts):
            np.testing.assert_array_equal(ca.p_W, cb.p_W)
            np.testing.assert_array_equal(ca.n_W, cb.n_W)
        np.testing.assert_array_equal(a.X_WH_path, b.X_WH_path)


def test_a_hardware_scenario_needs_its_station_and_the_loopback_its_bus():
    scenario = _scenario(hardware=True, lcm_url="memq://test_needs_station")
    with pytest.raises(ValueError, match="hardware scenario .* pass station=build_hardware_station"):
        StationRunner(scenario)
    with pytest.raises(ValueError, match="memq://test_other .* lcm_url: memq://test_needs_station"):
        loopback.Loopback("memq://test_other").station(scenario)
    with pytest.raises(ValueError, match="needs a memq:// URL"):
        loopback.Loopback("udpm://239.255.76.67:7667")


def test_the_loopback_needs_no_registry_and_the_interface_does_not_import_it():
    import ast
    import wrt_drake.hardware.interface as interface

    tree = ast.parse(Path(interface.__file__).read_text())
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)} | \
        {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
    assert "wrt_drake.hardware.loopback" not in imported and "wrt_drake.hardware.sim_driver" not in imported
    names = [node.names for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
             and node.module == "wrt_drake.hardware"]
    assert not any(alias.name == "loopback" for aliases in names for alias in aliases)


def test_the_hardware_station_implements_the_station_protocol_and_knows_no_truth_on_a_real_robot():
    from pydrake.systems.analysis import Simulator

    from wrt_drake.hardware.lockstep import LockstepSimulator
    from wrt_drake.systems.station_interface import Station

    url = "memq://test_protocol_real"
    real = build_hardware_station(_scenario(hardware=True, lcm_url=url), lcm=shared_lcm(url))
    assert isinstance(real, Station) and not real.has_scene_graph and real.simulated_robot is None
    assert not real.diagram.HasOutputPort("query_object")
    assert np.all(np.isnan(real.X_WO(None))) and np.all(np.isnan(real.X_WH(None)))
    simulator = Simulator(real.diagram)
    assert real.wrap_simulator(simulator) is simulator
    bus = loopback.Loopback("memq://test_protocol_loopback")
    scenario = _scenario(hardware=True, lcm_url=bus.url)
    behind = bus.station(scenario)
    assert isinstance(behind, Station) and behind.simulated_robot is bus.drivers[0]
    np.testing.assert_allclose(behind.X_WO(None), poses.planar_pose_matrix(*scenario.true_planar_pose()), atol=1e-12)
    wrapped = behind.wrap_simulator(Simulator(behind.diagram))
    assert isinstance(wrapped, LockstepSimulator) and wrapped.lockstep is behind.lockstep


# ---------------------------------------------------------------------------------------------- safety
def test_a_stale_status_stream_stops_motion_and_raises_naming_the_channel():
    bus = loopback.Loopback("memq://test_stale")
    commands = _record(bus.lcm, ch.ARM_COMMAND)
    scenario = _scenario(hardware=True, lcm_url=bus.url)
    runner = StationRunner(scenario, station=bus.station(scenario))
    request = ActionRequest(request_id=0, wrt=runner.station.goal_wrt(), X_WO=runner.station.X_WO_nominal)
    runner.request_source.set_request(runner.source_context, request)
    runner.simulator.AdvanceTo(0.3)                                 # transit under way
    lockstep = runner.station.lockstep
    lockstep.driver_running = False                                  # the robot goes silent
    t_stop = runner.context.get_time()
    with pytest.raises(HardwareFault, match=r"status stream WAM_STATUS is stale: no new message for 0\.1\d* s"):
        runner.simulator.AdvanceTo(t_stop + 1.0)
    t_raised = runner.context.get_time()
    bus.lcm.HandleSubscriptions(0)
    stale_after = runner.scenario.lcm_interface.stale_after_s
    assert t_stop + stale_after < t_raised <= t_stop + stale_after + 0.02
    times = np.array([m.utime * 1e-6 for m in commands])
    q = np.array([m.joint_position for m in commands])
    before = (times > t_stop - 0.1) & (times <= t_stop)
    assert np.ptp(q[before], axis=0).max() > 0.01                  # it was moving when the robot fell silent
    period = runner.scenario.lcm_interface.command_period_s
    held = times >= t_raised - period - 1e-9                        # published after the fault was latched
    assert held.sum() >= 2 and np.all(q[held] == q[held][0])        # only hold commands, then nothing
    assert times.max() <= t_raised + 1e-9
    wanted = runner.executor.GetOutputPort("arm.position").Eval(runner.executor_context)
    assert np.max(np.abs(wanted - q[held][0])) > 0.01               # although the executor still wanted to move


class ScriptedCommands(LeafSystem):
    """A misbehaving controller: a jump far outside the gantry's limits, an out-of-limit hand, then NaN."""

    def __init__(self, q_start):
        super().__init__()
        self._q_start = np.asarray(q_start, dtype=float)
        self.DeclareVectorOutputPort("arm.position", 6, self._arm)
        self.DeclareVectorOutputPort("hand.position", 4, self._hand)

    def _arm(self, context, output):
        t = context.get_time()
        q = self._q_start.copy()
        if t >= 0.02:
            q += [5.0, -0.3, 0.0, 2.0, 0.0, 0.0]       # x beyond +2 m, and far too fast
        if t >= 1.5:
            q[1] = np.nan
        output.SetFromVector(q)

    def _hand(self, context, output):
        output.SetFromVector([4.0, 3.0, -1.0, 1.0] if context.get_time() >= 0.02 else [0.0] * 4)


def test_out_of_limit_and_too_fast_commands_are_never_published():
    url = "memq://test_limits"
    scenario = _scenario(hardware=True, lcm_url=url)
    lcm = shared_lcm(url)
    arm_commands, hand_commands = _record(lcm, ch.ARM_COMMAND), _record(lcm, ch.HAND_COMMAND)
    q_start = make_kinematics(scenario).q_start
    station = build_hardware_station(scenario, lcm=lcm)
    _publish_status(lcm, 0, q_start)                                # memq:// delivers to existing subscribers only
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    script = builder.AddSystem(ScriptedCommands(q_start))
    builder.Connect(script.GetOutputPort("arm.position"), station.diagram.GetInputPort("arm.position"))
    builder.Connect(script.GetOutputPort("hand.position"), station.diagram.GetInputPort("hand.position"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    station.initialize(station.diagram.GetMyMutableContextFromRoot(simulator.get_mutable_context()))
    simulator.Initialize()
    period = scenario.lcm_interface.command_period_s
    robot_q = q_start.copy()
    with pytest.raises(RuntimeError, match=r"refused a non-finite command on arm\.position"):
        for k in range(1, 500):
            if arm_commands:                                         # an echo robot: it is where it was told
                robot_q = np.array(arm_commands[-1].joint_position)
            _publish_status(lcm, k * 4000, robot_q)
            simulator.AdvanceTo(k * period)
    limits = arm_limits("floating")
    q = np.array([m.joint_position for m in arm_commands])
    t = np.array([m.utime * 1e-6 for m in arm_commands])
    assert len(q) > 100 and np.all(np.isfinite(q))                 # the NaN command was never published
    assert np.all(q >= limits.lower) and np.all(q <= limits.upper)
    assert q[:, 0].max() == pytest.approx(limits.upper[0])          # clamped at the limit, not refused
    changed = np.flatnonzero(np.any(np.diff(q, axis=0) != 0, axis=1)) + 1
    assert len(changed) > 50                                        # it ramped, step by step
    source_period = scenario.execution.control_period_s
    previous = 0
    for i in changed:
        dt = min(t[i] - t[previous], source_period)
        assert np.all(np.abs(q[i] - q[previous]) <= limits.v_max * dt * (1 + 1e-9) + 1e-12), (i, q[i] - q[previous])
        previous = i
    hand = np.array([m.joint_position for m in hand_commands])
    assert np.all(hand[:, 0] <= np.pi) and np.all(hand[:, 1:] <= 2.44) and np.all(hand >= 0.0)
    assert hand[-1].tolist() == pytest.approx([np.pi, 2.44, 0.0, 1.0])


def test_the_first_status_is_awaited_and_a_silent_channel_is_named():
    url = "memq://test_silent"
    scenario = _scenario(hardware=True, lcm_url=url, lcm_interface={"first_message_timeout_s": 0.2})
    lcm = shared_lcm(url)
    q_start = make_kinematics(scenario).q_start
    station = build_hardware_station(scenario, lcm=lcm)
    _publish_status(lcm, 0, q_start, skip=(ch.FINGERTIP_FT[1], ch.CONTACTS))
    with pytest.raises(HardwareFault) as error:
        station.initialize(station.diagram.CreateDefaultContext())
    message = str(error.value)
    assert "no message on BHAND_FT_F2, BHAND_CONTACTS within 0.2 s on memq://test_silent" in message
    assert "WAM_STATUS" not in message and "BHAND_FT_F1" not in message


@pytest.mark.parametrize("nan, port, expected", [
    ((ch.ARM_STATUS, "position", 3), "arm.state_measured",
     r"WAM_STATUS: refusing the reading: joint_position_measured\[3\] \(gantry_yaw\) is nan"),
    ((ch.FINGERTIP_FT[1], "force", 1), "fingertip_wrenches",
     r"BHAND_FT_F2: refusing the reading of fingertip sensor f2_tip_ft: fy is nan"),
])
def test_a_nan_reading_is_refused_naming_the_sensor(nan, port, expected):
    url = f"memq://test_nan_{port}"
    scenario = _scenario(hardware=True, lcm_url=url)
    lcm = shared_lcm(url)
    station = build_hardware_station(scenario, lcm=lcm)
    _publish_status(lcm, 1, make_kinematics(scenario).q_start, nan=nan)
    station.wait_for_first_messages(1.0)
    context = station.diagram.CreateDefaultContext()
    station.absorb_messages(context)
    station.diagram.GetInputPort("arm.position").FixValue(context, np.zeros(6))
    station.diagram.GetInputPort("hand.position").FixValue(context, np.zeros(4))
    with pytest.raises(HardwareFault, match=expected):
        station.diagram.GetOutputPort(port).Eval(context)


def test_the_hand_status_and_contacts_survive_the_round_trip():
    from wrt_drake.task.observation import Contact, TactileFrame
    frame = TactileFrame(time=0.5, finger_of=dict(ch.FINGER_OF), contacts=(
        Contact("f2_tip_ft", "fingertip_ft", np.array([0.01, -0.02, 0.07]), np.array([0.0, 0.6, 0.8]), force=3.5,
                time=0.5),
        Contact("palm_pad", "pad", np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.0, -1.0]), time=0.5)))
    decoded = ch.decode_contacts(ch.lcmt_contact_results_for_viz.decode(ch.encode_contacts(500000, frame).encode()))
    assert decoded.time == 0.5 and [c.sensor for c in decoded.contacts] == ["f2_tip_ft", "palm_pad"]
    assert decoded.finger_contacts("f2")[0].force == pytest.approx(3.5)
    assert np.isnan(decoded.contacts[1].force) and decoded.finger_of["palm_pad"] is None
    np.testing.assert_array_equal(decoded.contacts[0].p_W, frame.contacts[0].p_W)
    q = np.linspace(0.1, 0.8, hand_layout.NUM_JOINTS)
    status = ch.lcmt_iiwa_status.decode(ch.encode_joint_status(7, q, -q, q).encode())
    np.testing.assert_array_equal(ch.decode_joint_status(status, hand_layout.JOINT_NAMES, ch.HAND_STATUS),
                                  np.concatenate([q, -q]))


# ------------------------------------------------------------------------------- CLI and docs/hardware.md
@pytest.mark.slow
def test_run_dry_run_prints_the_commands_and_sends_nothing_on_the_scenario_url(capsys):
    from wrt_drake.cli import main as cli_main

    code = cli_main(["run", "--scenario", "hardware_floating_can", "--policy", "open-loop", "--uncertainty", "none",
                     "--dry-run", "--print-period", "0.5"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "nothing is sent on udpm://239.255.76.67:7667?ttl=0" in out
    lines = [line for line in out.splitlines() if line.startswith("WAM_COMMAND ")]
    assert len(lines) >= 5 and all(len(line.split("[")[1].split(",")) == 6 for line in lines)
    assert "BHAND_COMMAND  t=" in out and "SUCCESS" in out


def test_sim_driver_runs_and_publishes_every_status_channel(capsys):
    from wrt_drake.cli import main as cli_main

    url = "memq://test_cli_driver"
    lcm = shared_lcm(url)
    seen = {name: 0 for name in ch.STATUS_CHANNELS}
    for name in ch.STATUS_CHANNELS:
        lcm.Subscribe(name, lambda data, name=name: seen.__setitem__(name, seen[name] + 1))
    code = cli_main(["sim-driver", "--scenario", "hardware_floating_can", "--lcm-url", url, "--duration", "0.04",
                     "--realtime-rate", "0", "--quiet"])
    lcm.HandleSubscriptions(0)
    out = capsys.readouterr().out
    assert code == 0 and "publishing WAM_STATUS, BHAND_STATUS, BHAND_FT_F1" in out
    assert all(count >= 10 for count in seen.values()), seen        # 0.04 s at 250 Hz, on every channel


def test_the_hardware_doc_documents_every_channel_and_message():
    section = HARDWARE_DOC.read_text()
    for channel in ch.CHANNELS:
        assert f"`{channel.name}`" in section and channel.message.__name__ in section
    assert ch.markdown_table() in section                            # the table is the one in channels.py
    for command in ("wrt-drake sim-driver --scenario", "wrt-drake run --scenario", "--dry-run"):
        assert command in section
