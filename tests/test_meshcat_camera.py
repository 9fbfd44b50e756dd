"""The Meshcat views open on the scene: the camera looks at the table and the object, for both robots.

What Meshcat was sent is read back from the saved replay (``StaticHtml()`` embeds every command) and from a
websocket client connected as a browser would (the live view). Meshcat stores the camera in three.js's
y-up frame: a Drake world point (x, y, z) is (x, z, -y) there."""

import asyncio

import msgpack
import numpy as np
import pytest
from meshcat_replay import replay_commands

from wrt_drake.app.meshcat_output import start_meshcat
from wrt_drake.cli import main as cli_main
from wrt_drake.scenario import TABLE_CENTRE_XY_M, TABLE_SIZE_M, PlanarPose, Scenario

#: Half the vertical field of view of Meshcat's default perspective camera (75 deg).
HALF_FOV_DEG = 37.5


def _from_three(v) -> np.ndarray:
    x, y, z = v
    return np.array([x, -z, y])


def camera_in_world(commands) -> tuple[np.ndarray, np.ndarray]:
    """The camera position and target (Drake world frame) that ``commands`` leave Meshcat with."""
    positions = [c["value"] for c in commands if c["type"] == "set_property"
                 and c["path"] == "/Cameras/default/rotated/<object>" and c["property"] == "position"]
    targets = [c["value"] for c in commands if c["type"] == "set_target"]
    assert positions and targets, "the camera was never set"
    offsets = [c["matrix"] for c in commands if c["type"] == "set_transform" and c["path"] == "/Cameras/default"]
    shift = np.asarray(offsets[-1], dtype=float).reshape(4, 4).T[:3, 3] if offsets else np.zeros(3)
    return _from_three(positions[-1]) + shift, _from_three(targets[-1])


def angle_off_axis_deg(camera, target, point) -> float:
    """The angle between the camera's line of sight and the direction to ``point``."""
    forward, to_point = target - camera, np.asarray(point, dtype=float) - camera
    cosine = forward @ to_point / np.linalg.norm(forward) / np.linalg.norm(to_point)
    return float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))


def assert_frames_the_scene(camera, target, scenario):
    x, y = scenario.nominal_pose.x_m, scenario.nominal_pose.y_m
    obj = np.array([x, y, 0.05])
    # The object near the middle of the picture and close enough to be more than a speck (Meshcat's default
    # view is 3.2 m from the origin; a 10 cm object there spans under 3 % of the picture's height).
    assert angle_off_axis_deg(camera, target, obj) < 15.0
    assert np.linalg.norm(camera - obj) < 2.5
    assert camera[2] > 0.3, "the camera looks down on the table, not from under it"
    # The table's near corners are in view, or at least not far outside it, and so is the robot's start.
    cx, cy = TABLE_CENTRE_XY_M
    for corner in ([cx - TABLE_SIZE_M[0] / 4, cy - TABLE_SIZE_M[1] / 4, 0.0],
                   [cx + TABLE_SIZE_M[0] / 4, cy - TABLE_SIZE_M[1] / 4, 0.0]):
        assert angle_off_axis_deg(camera, target, corner) < HALF_FOV_DEG + 10
    if scenario.robot == "wam":
        base_top = np.array([*scenario.wam_base[:2], 0.5])
        assert angle_off_axis_deg(camera, target, base_top) < HALF_FOV_DEG


@pytest.mark.parametrize("robot", ["floating", "wam"])
@pytest.mark.parametrize("nominal", [(0.0, 0.0), (0.2, -0.15)])
def test_the_saved_page_opens_framed_on_the_table_and_the_object(robot, nominal):
    scenario = Scenario(robot=robot, nominal_pose=PlanarPose(x_m=nominal[0], y_m=nominal[1]))
    meshcat = start_meshcat(scenario)
    camera, target = camera_in_world(replay_commands(meshcat.StaticHtml()))
    assert_frames_the_scene(camera, target, scenario)
    np.testing.assert_allclose(target[:2], nominal, atol=0.4)


def test_without_a_scenario_the_camera_is_left_alone():
    commands = replay_commands(start_meshcat().StaticHtml())
    assert not [c for c in commands if c["type"] == "set_target" or c.get("path", "").startswith("/Cameras")]


def test_a_browser_connecting_to_the_live_view_gets_the_framed_camera():
    tornado_websocket = pytest.importorskip("tornado.websocket")
    scenario = Scenario(robot="wam")
    meshcat = start_meshcat(scenario)

    async def first_messages():
        connection = await tornado_websocket.websocket_connect(meshcat.ws_url())
        received = []
        while True:
            try:
                message = await asyncio.wait_for(connection.read_message(), 2.0)
            except asyncio.TimeoutError:
                break
            if not isinstance(message, bytes):
                break
            received.append(msgpack.unpackb(message, raw=False, strict_map_key=False))
        connection.close()
        return received

    camera, target = camera_in_world(asyncio.run(first_messages()))
    assert_frames_the_scene(camera, target, scenario)


@pytest.mark.slow
def test_the_simulate_replay_opens_on_the_scene(tmp_path):
    page = tmp_path / "replay.html"
    assert cli_main(["simulate", "--object", "can", "--html", str(page), "--json"]) == 0
    camera, target = camera_in_world(replay_commands(page.read_text()))
    assert_frames_the_scene(camera, target, Scenario(robot="floating", object="can"))
