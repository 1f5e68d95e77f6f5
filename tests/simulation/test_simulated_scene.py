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


def test_shapes_out_of_an_eyes_view_are_left_out_and_the_image_is_the_same(view):
    """View.look leaves out the mesh shapes wholly outside an eye's view (OutOfView): the same
    image and segmentation as drawing every shape, in poses where some are left out and the
    others drawn, and the client's colours given back after each image."""
    cull = view.out_of_view
    assert len(cull.shapes) == 6  # the render model's mesh shapes: two on r_shoulder_3
    left_out, drawn_and_seen = set(), set()
    for q in ([-35, 35, 0, 50], [-45, 45, -10, 40], [-45, 25, 10, 60], [-25, 25, -10, 40],
              [-45, 45, 10, 60], [-25, 45, 10, 40]):
        view.set_state([np.radians(v) for v in q] + [0, 0, 0], [0.0] * piano.NUM_KEYS)
        for eye in cameras.EYES:
            hidden = cull.hidden(view.eyes[eye])
            rgb, seg = cull.render(view.eyes[eye])
            full_rgb, full_seg = cameras.render(view.eyes[eye], view.client)  # every shape drawn
            assert np.array_equal(rgb, full_rgb) and np.array_equal(seg, full_seg), (q, eye)
            for n, (link, *_rest) in enumerate(cull.shapes):
                if n in hidden:
                    left_out.add(n)
                elif cameras.link_mask(full_seg, view.robot.id, link).any():
                    drawn_and_seen.add(n)
            shapes = {l for n, (l, *_r) in enumerate(cull.shapes) if n not in hidden}
            assert all(not cameras.link_mask(full_seg, view.robot.id, l).any()
                       for l, *_r in cull.shapes if l not in shapes)  # a link left out shows nowhere
    big = {n for n, (link, i, *_r) in enumerate(cull.shapes) if link == view.robot.link["r_shoulder_3"]}
    assert big <= left_out and big & drawn_and_seen  # the upper arm's meshes: out of view, and in view


def test_robot_laid_over_the_still_keyboard_is_the_image_of_both(view):
    """View.look with the keys still draws the robot alone over the keyboard drawn alone
    (StillKeyboard): the same image and segmentation as drawing both at once, where the
    arm hides the keyboard too, keys up or pressed."""
    still = view.still_keyboard
    rng = np.random.default_rng(0)
    counts = dict(still.counts)
    robot_over_keys = 0
    for i, q in enumerate(([-35, 35, 0, 50], [-45, 45, -10, 40], [-25, 25, 10, 60], [-45, 25, 10, 60],
                           [-30, 40, -5, 55], [-40, 30, 5, 45])):
        keys = [0.0] * piano.NUM_KEYS if i < 3 else (-0.01 * rng.random(piano.NUM_KEYS)).tolist()
        for _ in range(3):  # the same state three times: drawn whole, then laid over, twice
            view.set_state([np.radians(v) for v in q] + [0, 0, 0], keys)
            for eye in cameras.EYES:
                rgb, _, _ = view.look(eye)
                full_rgb, full_seg = cameras.render(view.eyes[eye], view.client)
                assert np.array_equal(rgb, full_rgb), (q, eye)
                layer = still._layer.get(eye)
                if layer is not None:
                    assert layer[0] == view.keys
                    rgb, seg = still.render(eye, view.eyes[eye], view.keys)
                    assert np.array_equal(rgb, full_rgb) and np.array_equal(seg, full_seg), (q, eye)
                    robot_over_keys += int((cameras.body_mask(full_seg, view.robot.id) & (layer[3] >= 0)).sum())
    done = {k: still.counts[k] - counts[k] for k in counts}
    assert done["whole"] == 2 * 4 and done["laid_over"] >= 2 * 14  # whole: at the first image of each key state
    assert robot_over_keys > 100  # the arm in front of the keyboard: the depth decides


def test_seen_link_counts_and_centres_a_links_pixels_exactly():
    """seen_link's count and centroid are np.nonzero's, to the last bit, on masks of every
    size; other bodies' and links' pixels and the background left out."""
    rng = np.random.default_rng(0)
    for trial in range(40):
        seg = (rng.integers(0, 3, (240, 320)) + ((rng.integers(-1, 30, (240, 320)) + 1) << 24)).astype(np.int32)
        seg[rng.random((240, 320)) < rng.random()] = -1
        if trial % 2:  # one small patch of the link on the background
            seg[:] = -1
            r, c = rng.integers(0, 240), rng.integers(0, 320)
            seg[r:r + rng.integers(1, 30), c:c + rng.integers(1, 30)] = 1 + (29 << 24)
        for body, link in ((1, 28), (0, -1), (2, 5)):
            rows, cols = np.nonzero((seg >= 0) & ((seg & 0xFFFFFF) == body) & ((seg >> 24) - 1 == link))
            n, (u, v) = cameras.seen_link(seg, body, link)
            assert n == len(rows)
            if n:
                assert (u, v) == (float(cols.mean() + 0.5), float(rows.mean() + 0.5))
            else:
                assert np.isnan(u) and np.isnan(v)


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


def test_the_fingertip_is_the_hands_only_contact_and_presses_one_key(tmp_path):
    """babble.fingertip (params.yaml's): a sphere in the hand link's own collision shape, beside
    its mesh. Pushed down onto the keyboard of params.yaml, the hand touches the keys with the
    sphere alone (every contact point on its surface), keys sound, and never two at once; the
    sphere is part of the rigid hand (at the hand link's frame offset, it cannot give way)."""
    from pipeline.capture.config import load
    from pipeline.capture.record import scene_config
    cfg = load("params.yaml")
    assert cfg.fingertip is not None
    s = Scene(scene_config(cfg))
    try:
        shapes = p.getCollisionShapeData(s.robot.id, s.robot.hand, physicsClientId=s.physics)
        spheres = [sh for sh in shapes if sh[2] == p.GEOM_SPHERE]
        assert len(shapes) >= 2 and len(spheres) == 1 and spheres[0][3][0] == pytest.approx(cfg.fingertip[3])
        centre, radius = np.array(cfg.fingertip[:3]), cfg.fingertip[3]
        above, press = np.array([-27.4, 33.2, -1.9, 56.0]), np.array([-37.0, 29.0, -8.5, 43.5])  # babbled: over D, on D
        s.set_arm_positions(above)
        for _ in range(10):
            s.step()
        events, contacts, most = [], 0, 0
        s.set_arm_velocity((press - above) / 2.0)  # down onto the key in 2 s
        for _ in range(480):
            events += s.step()
            pos, rot = s.robot.link_pose(s.robot.hand)
            for c in p.getContactPoints(bodyA=s.robot.id, bodyB=s.piano.id, linkIndexA=s.robot.hand,
                                        physicsClientId=s.physics):
                contacts += 1
                assert abs(np.linalg.norm(rot.T @ (np.array(c[5]) - pos) - centre) - radius) < 1e-3
            most = max(most, sum(s.piano.sounding))
        assert contacts > 0 and any(e.kind == "note_on" for e in events) and most == 1
    finally:
        s.close()
