"""The lab-like world behind the bus: drawn from the trial's seed, simulated by the driver only, the status
latency seen on the bus, the nominal world through the bus equal to the direct trial, campaigns that say
which world they ran in and never mix two.

Every bus is an in-process ``memq://`` one.
"""

import json

import numpy as np
import pytest
from drake import lcmt_contact_results_for_viz, lcmt_force_torque, lcmt_iiwa_status
from pydrake.multibody.plant import ContactModel

from wrt_drake.experiments.campaign import Campaign, CampaignError, Trial
from wrt_drake.experiments.executors import LocalPool
from wrt_drake.experiments.results import ResultsError, read_results, results_path, write_manifest
from wrt_drake.experiments.runner import run_campaign
from wrt_drake.experiments.stand_in import stand_in_trial
from wrt_drake.experiments.trial import run_trial
from wrt_drake.hardware import channels as ch
from wrt_drake.hardware import loopback
from wrt_drake.hardware.interface import shared_lcm
from wrt_drake.hardware.sim_driver import SimDriver
from wrt_drake.hardware.world import WORLDS, WorldDraw, WorldError, WorldPerturbation
from wrt_drake.objects.spec import load_object
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.station_runner import StationRunner

LAB = WORLDS["lab"]
STATUS_TYPES = {ch.ARM_STATUS: lcmt_iiwa_status, ch.HAND_STATUS: lcmt_iiwa_status,
                **{name: lcmt_force_torque for name in ch.FINGERTIP_FT}, ch.CONTACTS: lcmt_contact_results_for_viz}


# ----------------------------------------------------------------------------------------------- the draw
def test_the_lab_world_is_drawn_from_the_seed_alone():
    assert LAB.draw(9003) == LAB.draw(9003)                       # same seed, same factors
    draws = [LAB.draw(seed) for seed in range(200)]
    assert len({(d.friction_scale, d.mass_scale) for d in draws}) == 200    # different seeds, different factors
    friction = np.array([d.friction_scale for d in draws])
    mass = np.array([d.mass_scale for d in draws])
    for factors in (friction, mass):                               # uniform over [0.7, 1.3]: the whole range
        assert factors.min() >= 0.7 and factors.max() <= 1.3
        assert factors.min() < 0.72 and factors.max() > 1.28 and abs(factors.mean() - 1.0) < 0.03
    assert abs(np.corrcoef(friction, mass)[0, 1]) < 0.2            # two draws, not one factor used twice
    fixed = {(d.contact_model, d.sensor_noise_scale, d.status_latency_s) for d in draws}
    assert fixed == {("hydroelastic_with_fallback", 2.0, 0.010)}
    assert draws[0].status_delay_ticks(0.004) == 3                  # 10 ms at the 4 ms tick: never less than 10 ms
    assert draws[0].status_delay_ticks(0.005) == 2 and draws[0].status_delay_ticks(0.010) == 1
    nominal = WORLDS["nominal"].draw(9003)
    assert nominal.is_nominal and nominal.status_delay_ticks(0.004) == 0 and not draws[0].is_nominal


def test_a_bad_world_is_refused_naming_the_field():
    with pytest.raises(WorldError, match="mass_scale must be a range"):
        WorldPerturbation("bad", mass_scale=(1.3, 0.7))
    with pytest.raises(WorldError, match="unknown contact model 'soft'"):
        WorldPerturbation("bad", contact_model="soft")
    with pytest.raises(WorldError, match="status_latency_s must be >= 0"):
        WorldPerturbation("bad", status_latency_s=-0.01)


# ------------------------------------------------------------------------------------- the driver's world
@pytest.mark.slow
def test_the_draw_reaches_the_drivers_plant_and_not_the_controller():
    scenario = scenario_from_dict({"robot": "floating", "object": "can", "seed": 3, "hardware": True,
                                   "lcm_url": "memq://test_lab_plant"})
    draw = LAB.draw(scenario.seed)
    bus = loopback.Loopback(scenario.lcm_url)
    station = bus.station(scenario, world=draw)
    driver = bus.drivers[0]
    nominal = load_object("can")
    # The controller keeps the nominal model: its object, its scenario.
    assert station.object_spec == nominal and station.scenario == scenario
    assert scenario.plant.contact_model == "point"
    # The driver's plant: the object's mass and friction (and the table's, which the station makes equal to the
    # object's) off by the drawn factors, hydroelastic contact, the fingertip noise doubled.
    plant, body = driver.station.plant, driver.station.object_body
    assert plant.get_contact_model() == ContactModel.kHydroelasticWithFallback
    np.testing.assert_allclose(body.default_mass() / nominal.mass_kg, draw.mass_scale, rtol=1e-6)
    inspector = driver.station.scene_graph.model_inspector()
    geometries = {inspector.GetName(g): g for g in inspector.GetAllGeometryIds()
                  if inspector.GetProximityProperties(g) is not None}
    mu = {name: inspector.GetProximityProperties(g).GetProperty("material", "coulomb_friction").static_friction()
          for name, g in geometries.items() if name.startswith(("can::", "table"))}
    assert any(name.startswith("can::") for name in mu) and any(name.startswith("table") for name in mu)
    for name, value in mu.items():
        np.testing.assert_allclose(value / nominal.friction, draw.friction_scale, rtol=1e-6, err_msg=name)
    for key in ("fingertip_location_sigma_m", "fingertip_normal_sigma_deg"):
        assert getattr(driver.scenario.sensors, key) == 2.0 * getattr(scenario.sensors, key)
    # Hydroelastic contact where the hand holds the object: after a grasp and lift, every contact is a
    # contact surface between the hand and the object (the compliant object against the rigid hand).
    runner = StationRunner(scenario, station=station)
    result = runner.execute(station.goal_wrt(), station.X_WO_nominal, lift=True)
    assert result.success
    contacts = driver.station.diagram.GetOutputPort("contact_results").Eval(
        driver.station.diagram.GetMyContextFromRoot(driver.context))
    assert contacts.num_hydroelastic_contacts() >= 2 and contacts.num_point_pair_contacts() == 0
    object_geometries = set(plant.GetCollisionGeometriesForBody(body))
    for i in range(contacts.num_hydroelastic_contacts()):
        surface = contacts.hydroelastic_contact_info(i).contact_surface()
        assert len({surface.id_M(), surface.id_N()} & object_geometries) == 1
    bus.close()


def _status_streams(url: str, world: WorldDraw | None, ticks: int):
    """Every status message a floating-hand driver publishes while it moves the hand down, and the newest
    timestamp (us) on each channel after each tick."""
    scenario = scenario_from_dict({"robot": "floating", "object": "can", "seed": 1})
    lcm = shared_lcm(url)
    driver = SimDriver(scenario, lcm, world=world)
    streams = {name: [] for name in ch.STATUS_CHANNELS}
    for name in ch.STATUS_CHANNELS:
        lcm.Subscribe(name, lambda data, name=name: streams[name].append(STATUS_TYPES[name].decode(data)))
    q = driver.station.kinematics.q_start.copy()
    q[2] -= 0.05                                                    # the gantry's z: move the hand down 5 cm
    lcm.Publish(ch.ARM_COMMAND, ch.encode_joint_command(0, q).encode())
    h = scenario.plant.time_step
    newest = []
    for k in range(1, ticks + 1):
        driver.advance_to(k * h)
        lcm.HandleSubscriptions(0)
        newest.append({name: ch.utime_of(messages[-1]) for name, messages in streams.items()})
    return streams, newest, h


def test_the_status_latency_delays_every_status_stream_by_its_ticks_on_the_bus():
    ticks = 20
    direct, direct_newest, h = _status_streams("memq://test_lab_latency_none", None, ticks)
    delayed, delayed_newest, _ = _status_streams("memq://test_lab_latency_10ms",
                                                 WorldDraw(status_latency_s=0.010), ticks)
    delay = 3                                                       # ceil(10 ms / 4 ms)
    for k in range(1, ticks + 1):
        for name in ch.STATUS_CHANNELS:
            assert direct_newest[k - 1][name] == round(k * h * 1e6)
            assert delayed_newest[k - 1][name] == round(max(k - delay, 0) * h * 1e6), (name, k)
    # The delayed stream is the undelayed one, later: each message equals the undelayed one of its timestamp.
    by_utime = {m.utime: m.joint_position_measured for m in direct[ch.ARM_STATUS]}
    for message in delayed[ch.ARM_STATUS]:
        assert message.joint_position_measured == by_utime[message.utime]
    z = [m.joint_position_measured[2] for m in direct[ch.ARM_STATUS]]
    assert z[0] - z[-1] > 0.01                                      # the hand moved, so the comparison means something


# ------------------------------------------------------------------------------------------ trials, campaigns
IGNORED = {"wall_time_s", "host", "pid", "finished_at", "code", "episode_wall_time_s", "through_lcm", "world",
           "world_draw"}


def _comparable(record: dict) -> dict:
    """A record without what differs between two runs of the same episode (timing, host) or names the path."""
    kept = {key: value for key, value in record.items() if key not in IGNORED}
    kept["steps"] = [{k: v for k, v in step.items() if k != "selection_time_s"} for step in kept["steps"]]
    return kept


@pytest.mark.slow
def test_the_nominal_world_through_the_bus_reproduces_the_direct_trial():
    campaign = Campaign(objects=("can",), uncertainties=("low",), strategies=("rrg-goal",), trials=1, seed=9003)
    direct_trial = campaign.expand()[0]
    bus_trial = Campaign(**{**campaign.__dict__, "through_lcm": True}).expand()[0]
    assert (bus_trial.seed, bus_trial.pose_seed) == (direct_trial.seed, direct_trial.pose_seed)
    direct, through = run_trial(direct_trial), run_trial(bus_trial)
    assert through["status"] != "error", through["failure_reason"]
    assert direct["actions"] >= 2                                   # it probed before grasping: a real episode
    assert _comparable(through) == _comparable(direct)
    assert through["through_lcm"] is True and through["world"] == "nominal"
    assert through["world_draw"]["world"] == "nominal" and through["world_draw"]["status_delay_ticks"] == 0
    assert not {"through_lcm", "world", "world_draw"} & set(direct)   # the direct record is as it always was


def test_the_direct_nominal_path_leaves_manifests_and_records_as_they_were():
    campaign = Campaign(objects=("can",), trials=1)
    assert not {"through_lcm", "world"} & set(campaign.to_dict())
    trial = campaign.expand()[0]
    assert not {"through_lcm", "world"} & set(trial.to_dict())
    assert Trial.from_dict(trial.to_dict()) == trial                # an old record reads as direct, nominal
    lab = Campaign(objects=("can",), trials=1, through_lcm=True, world="lab").validated()
    assert lab.to_dict()["through_lcm"] is True and lab.to_dict()["world"] == "lab"
    lab_trial = lab.expand()[0]
    assert Trial.from_dict(lab_trial.to_dict()) == lab_trial and lab_trial.world == "lab"
    assert (lab_trial.seed, lab_trial.pose_seed) == (trial.seed, trial.pose_seed)   # the same trial, another world
    with pytest.raises(CampaignError, match="needs the path through the bus"):
        Campaign(objects=("can",), world="lab").validated()
    with pytest.raises(CampaignError, match="unknown world 'moon'"):
        Campaign(objects=("can",), through_lcm=True, world="moon").validated()


def test_resume_refuses_to_mix_worlds(tmp_path, capsys):
    from wrt_drake.cli import main as cli_main

    lab = Campaign(objects=("can",), uncertainties=("low",), strategies=("rrg-goal",), trials=2, through_lcm=True,
                   world="lab")
    out = tmp_path / "lab"
    run_campaign(lab, out, executor=LocalPool(1), trial_fn=stand_in_trial)
    records = read_results(results_path(out)).records
    assert len(records) == 2 and all(r["world"] == "lab" and r["through_lcm"] is True for r in records)
    assert json.loads((out / "campaign.json").read_text())["campaign"]["world"] == "lab"
    before = results_path(out).read_bytes()
    code = cli_main(["experiment", "--out", str(out), "--resume", "--world", "nominal", "--no-progress"])
    assert code == 2 and "world: recorded 'lab', now 'nominal'" in capsys.readouterr().err
    assert results_path(out).read_bytes() == before
    # Records of another world under this world's manifest (a trial id does not name its world): refused too.
    mixed = tmp_path / "mixed"
    direct = Campaign(**{**lab.__dict__, "through_lcm": False, "world": "nominal"})
    run_campaign(direct, mixed, executor=LocalPool(1), trial_fn=stand_in_trial)
    write_manifest(mixed, lab.validated())
    with pytest.raises(ResultsError, match="2 record\\(s\\) ran on another path .*world nominal"):
        run_campaign(lab, mixed, resume=True, executor=LocalPool(1), trial_fn=stand_in_trial)


def test_the_world_needs_the_bus_on_the_command_line_and_help_teaches_both(tmp_path, capsys):
    from wrt_drake.cli import main as cli_main

    out = tmp_path / "runs"
    code = cli_main(["experiment", "--objects", "can", "--world", "lab", "--out", str(out)])
    assert code == 2 and "(--through-lcm)" in capsys.readouterr().err and not out.exists()
    with pytest.raises(SystemExit):
        cli_main(["experiment", "--help"])
    text = capsys.readouterr().out
    assert "--through-lcm" in text and "--world WORLD" in text and "nominal" in text and "lab" in text
    code = cli_main(["experiment", "--objects", "can", "--trials", "1", "--through-lcm", "--world", "lab",
                     "--out", str(out), "--dry-run"])
    assert code == 0 and "through the LCM bus, world lab" in capsys.readouterr().err
