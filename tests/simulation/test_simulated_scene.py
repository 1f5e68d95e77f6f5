"""The simulated robot, keyboard, skin and eyes, checked directly (no babbling)."""

import numpy as np
import pybullet as p
import pytest

from pipeline.simulation import cameras, piano
from pipeline.simulation.robot import Robot
from pipeline.simulation.scene import Scene, SceneConfig, View

CONFIG = SceneConfig()


@pytest.fixture(scope="module")
def scene():
    s = Scene(CONFIG)
    yield s
    s.close()


@pytest.fixture(scope="module")
def view():
    v = View(CONFIG)
    yield v
    v.close()


def test_frozen_physics_model_has_the_same_kinematics_as_the_full_model(scene, view):
    assert scene.robot.num_joints == 7  # four arm joints and the wrist; the rest is frozen
    for q in ([-35, 35, 0, 50], [-55, 20, 30, 80], [-20, 50, -10, 30]):
        scene.set_arm_positions(q)
        joints, keys = scene.view_state()
        view.set_state(joints, keys)
        pos, rot = scene.robot.link_pose(scene.robot.hand)
        assert np.allclose(pos + rot @ view.hand_point, view.hand_position(), atol=1e-9)
    scene.set_arm_positions([-35, 35, 0, 50])


def test_arm_mass_is_plausible(scene):
    # sensor frames without inertials would otherwise weigh 1 kg each (a 25 kg forearm)
    masses = [p.getDynamicsInfo(scene.robot.id, j, physicsClientId=scene.physics)[0]
              for j in range(scene.robot.num_joints)]
    assert 1.0 < sum(masses) < 5.0


def test_arm_holds_still_under_a_zero_command(scene):
    scene.set_arm_positions([-35, 35, 0, 50])
    scene.set_arm_velocity([0, 0, 0, 0])
    for _ in range(240):
        scene.step()
    q, _ = scene.arm_state()
    assert np.allclose(q, [-35, 35, 0, 50], atol=0.5)


def test_true_hand_pixel_matches_the_rendered_hand(view):
    view.set_state([np.radians(v) for v in (-35, 35, 0, 50, 0, 0, 0)], [0.0] * piano.NUM_KEYS)
    gt = view.ground_truth()
    for eye in cameras.EYES:
        u, v, depth, seen = gt[eye]
        assert seen and 0.2 < depth < 0.8
        _, seg = cameras.render(view.eyes[eye], view.client)
        mask = cameras.link_mask(seg, view.robot.id, view.robot.hand)
        ys, xs = np.nonzero(mask)
        assert mask[int(v), int(u)]  # the projected centre lands on the hand
        assert abs(xs.mean() - u) < 12 and abs(ys.mean() - v) < 12


def test_render_model_draws_the_same_image_as_the_full_robot(view):
    """The links left out of the render model are out of view: same pixels with them."""
    client = p.connect(p.DIRECT)
    try:
        full = Robot(client)  # every link, as loaded from icub-models
        full.reset_pose()
        p.loadURDF(piano._urdf_path(), basePosition=list(CONFIG.keyboard_position),
                   useFixedBase=True, physicsClientId=client)
        for q in ([-35, 35, 0, 50], [-60, 15, 35, 85], [-15, 55, -15, 25]):
            rad = [np.radians(v) for v in q] + [0, 0, 0]
            view.set_state(rad, [0.0] * piano.NUM_KEYS)
            for idx, v in zip(full.arm, rad):
                p.resetJointState(full.id, idx, v, physicsClientId=client)
            for eye in cameras.EYES:
                a, _ = cameras.render(view.eyes[eye], view.client, segmentation=False)
                b, _ = cameras.render(view.eyes[eye], client, segmentation=False)
                assert np.array_equal(a, b), (q, eye)
    finally:
        p.disconnect(client)


def test_eyes_are_on_the_head_68mm_apart_and_look_down(view):
    left, right = view.eyes["left"], view.eyes["right"]
    assert np.isclose(np.linalg.norm(left.position - right.position), 0.068)
    assert left.rotation[2, 2] < -0.5  # optical z (gaze) points well below the horizon


def test_pushing_the_hand_onto_a_key_touches_and_sounds_it(scene):
    """Drive the arm down onto the keyboard with a velocity command, then lift it."""
    scene.set_arm_positions([-35, 35, 0, 50])
    for _ in range(10):
        scene.step()
    assert not scene.skin.read()["touch"] and not any(scene.piano.sounding)
    events, touched = [], False
    scene.set_arm_velocity([20, 0, 0, 0])  # shoulder pitch up: the arm lowers onto the keys
    for _ in range(480):
        events += scene.step()
        touched |= scene.skin.read()["touch"]
    assert touched
    ons = [e for e in events if e.kind == "note_on"]
    assert ons and all(1 <= e.velocity <= 127 for e in ons)
    assert all(scene.piano.positions()[e.key] < -piano.OFF_FRACTION * piano.TRAVEL
               for e in ons if scene.piano.sounding[e.key])
    reading = scene.skin.read()
    assert reading["taxels"].shape == (60,) and reading["force"] > 0
    scene.set_arm_velocity([-20, 0, 0, 0])  # and back up: the keys spring back, notes stop
    for _ in range(480):
        events += scene.step()
    scene.set_arm_velocity([0, 0, 0, 0])
    assert not any(scene.piano.sounding)
    assert np.all(scene.piano.positions() > -0.001)
    offs = [e for e in events if e.kind == "note_off"]
    assert sorted(e.key for e in offs) == sorted(e.key for e in ons)


def test_keys_stop_at_their_travel(scene):
    assert np.all(scene.piano.positions() >= -piano.TRAVEL - 1e-3)
