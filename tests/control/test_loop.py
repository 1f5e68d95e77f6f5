"""The closed loop in the real simulator: the model and the Cartesian baseline move the hand
towards a reachable target; bad targets are reported; commands saturate; the model sees only
the imitation case."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pipeline import layout
from pipeline.capture.record import scene_config
from pipeline.control.cartesian import CartesianController, Kinematics, end_effector_offset, reproject, triangulate
from pipeline.control.loop import ModelController, check_case, hold, run_target
from pipeline.control.targets import Target
from pipeline.errors import DataError, ParamError

START = np.array([-35.0, 35.0, 0.0, 50.0])
GOAL = START + np.array([-6.0, 4.0, 6.0, 10.0])


@pytest.fixture(scope="module")
def kin(plant, babble):
    k = Kinematics(scene_config(babble), plant.limits)
    yield k
    k.close()


@pytest.fixture(scope="module")
def goal_v(plant):
    """Where the robot sees its own hand at GOAL: a target it can reach."""
    return plant.place(GOAL).v


def constant_target(v, steps, start=START):
    return Target("test", "babbling", np.arange(steps + 1), np.arange(steps + 1) / 4.0,
                  np.tile(np.asarray(v, float), (steps + 1, 1)), np.asarray(start, float), "test")


def px_distance(a, b):
    d = np.asarray(a) - np.asarray(b)
    return float((np.hypot(d[0], d[1]) + np.hypot(d[2], d[3])) / 2)


def path_target(plant):
    """A reachable path from START to GOAL, one step per sample (the robot's own views at poses
    on the way), then GOAL held for two steps."""
    path = [plant.place(START + (GOAL - START) * a).v for a in np.linspace(0, 1, 7)]
    return Target("path", "babbling", np.arange(9), np.arange(9) / 4, np.array(path + [path[-1]] * 2), START, "t")


def steering(plant, steering_model, imitate_cfg, gain=1.0):
    """The steering model in the loop (gain: the command's, 1 as in the pipeline), on the path
    and on GOAL held from the start: (d0, distances to GOAL on the path, the path's tracking
    errors, distances to GOAL when it is held from the start)."""
    net, norm = steering_model
    goal_v = plant.place(GOAL).v
    ctrl = ModelController(net, norm, layout.mask_of(["q_prev", "v_t", "v_prev"]), "u_prev", plant.controls, gain=gain)
    run = run_target(plant, ctrl, path_target(plant), imitate_cfg)
    assert [r["status"] for r in run.rows] == ["ok"] * 8
    d0 = px_distance(plant.place(START).v, goal_v)
    dist = [px_distance(r["v"], goal_v) for r in run.rows]
    err = [px_distance(r["v"], r["target"]) for r in run.rows]
    held = run_target(plant, ctrl, constant_target(goal_v, 5), imitate_cfg)
    return d0, dist, err, [px_distance(r["v"], goal_v) for r in held.rows]


def check_steers(d0, dist, err, held):
    """The hand goes where the targets lead: the distance to GOAL shrinks at each of the path's
    first four steps and to under 0.6 d0 there (the path's target is then at 0.5 d0: a hand one
    step behind it is at 0.67 d0), gets within a quarter of d0 and ends within a half; the hand stays near the moving target; held from the start, GOAL is reached (a
    quarter of d0) and kept. Zero commands keep every distance at d0; a flipped sign grows it."""
    assert d0 > 20  # the goal is well away from the start
    assert all(b < a for a, b in zip([d0] + dist[:3], dist[:4])), (d0, dist)  # closer at every step on the way
    assert dist[3] < 0.6 * d0 and min(dist) < 0.25 * d0 and dist[-1] < 0.5 * d0, (d0, dist)
    assert max(err[:6]) < 0.4 * d0, err  # near the path all along (measured: 7.5 px at most, of 33)
    assert held[0] < d0 and min(held) < 0.25 * d0 and held[-1] < 0.25 * d0, (d0, held)


def test_the_model_moves_the_hand_towards_a_reachable_target(plant, steering_model, imitate_cfg):
    """On a path from the start to GOAL the hand follows and the distance to GOAL shrinks; with
    GOAL held from the start, the hand goes there."""
    check_steers(*steering(plant, steering_model, imitate_cfg))


@pytest.mark.parametrize("gain", [0.0, -1.0], ids=["zero_commands", "flipped_sign"])
def test_a_broken_loop_fails_the_steering_check(plant, steering_model, imitate_cfg, gain):
    """The steering check can fail: the same model and loop with the command zeroed or its sign
    flipped does not pass it."""
    d0, dist, err, held = steering(plant, steering_model, imitate_cfg, gain=gain)
    with pytest.raises(AssertionError):
        check_steers(d0, dist, err, held)
    assert min(dist + held) > 0.9 * d0, (d0, dist, held)  # it never gets near GOAL


def test_the_end_effector_baseline_places_the_end_effector_frame_at_a_reachable_target(plant, goal_v, imitate_cfg, kin):
    """The paper's baseline (the default point): iKin's palm frame goes to the triangulated target,
    and so the hand centre, 1.8 cm away in the hand, does not: the tracked blob is not the palm frame."""
    assert imitate_cfg.cartesian_point == "end_effector"
    cart = CartesianController(kin, plant.eyes, imitate_cfg, 1 / plant.babble.sample_rate, plant.dt_control)
    assert cart.point == "end_effector" and cart.name == "cartesian"
    run = run_target(plant, cart, constant_target(goal_v, 4), imitate_cfg, reach=cart.reach)
    assert [r["status"] for r in run.rows] == ["ok"] * 4
    q = np.radians(run.rows[-1]["q"])
    point = triangulate(plant.eyes, goal_v)
    assert np.linalg.norm(kin.end_effector(q) - point) < 0.01
    assert np.linalg.norm(kin.hand(q) - point) > 0.01  # the other point of the hand is elsewhere
    # the end-effector as the physics scene has it (its r_hand link pose + the URDF offset)
    pos, rot = plant.scene.robot.link_pose(plant.scene.robot.hand)
    assert np.linalg.norm(pos + rot @ end_effector_offset() - point) < 0.01
    assert px_distance(run.rows[-1]["v"], goal_v) < px_distance(plant.place(START).v, goal_v)


def test_the_end_effector_offset_is_composed_from_the_urdf_fixed_joints(tmp_path):
    real = end_effector_offset()
    assert np.allclose(real, [-0.05765429784284365, -0.005556799999999987, 0.013693832308330513])  # icub-models
    urdf = tmp_path / "chain.urdf"
    urdf.write_text("""<robot name="t"><link name="hand"/><link name="mid"/><link name="tip"/>
      <joint name="a" type="fixed"><parent link="hand"/><child link="mid"/>
        <origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/></joint>
      <joint name="b" type="fixed"><parent link="mid"/><child link="tip"/><origin xyz="0.2 0 0.05"/></joint>
    </robot>""")
    assert np.allclose(end_effector_offset(urdf, "tip", "hand"), [0.1, 0.2, 0.05])  # b's x turned 90 deg about z
    with pytest.raises(DataError, match="chain.urdf"):
        end_effector_offset(urdf, "absent_frame", "hand")


def test_the_hand_centre_reference_places_the_hand_centre(plant, goal_v, imitate_cfg, kin):
    cart = CartesianController(kin, plant.eyes, imitate_cfg, 1 / plant.babble.sample_rate, plant.dt_control,
                               point="hand_centre", name="cartesian_hand_centre")
    run = run_target(plant, cart, constant_target(goal_v, 4), imitate_cfg, reach=cart.reach)
    assert [r["status"] for r in run.rows] == ["ok"] * 4
    # the hand centre gets to the triangulated target (the joints need not be GOAL's: 4 joints, a 3D point) ...
    hand = kin.hand(np.radians(run.rows[-1]["q"]))
    assert np.linalg.norm(hand - triangulate(plant.eyes, goal_v)) < 0.01
    # ... which is off GOAL's hand by the tracker's error (its blob centroid is not the mesh's)
    assert np.linalg.norm(hand - kin.hand(np.radians(GOAL))) < 0.06  # measured over the babbling: p95 5.9 cm
    assert px_distance(run.rows[-1]["v"], goal_v) < 10.0 < px_distance(plant.place(START).v, goal_v)


def test_calibration_recovers_the_tracked_point_from_encoders_and_v(plant, kin):
    """v made by projecting a known point of the hand (and a fifth of the frames spoiled by 5 cm):
    the calibration finds that point in the hand frame, and the controller on it places it."""
    from pipeline.control.cartesian import calibrate

    rng = np.random.default_rng(0)
    lim = plant.limits
    q = rng.uniform(lim[:, 0], lim[:, 1], size=(80, 4))
    local = kin.locals["end_effector"] + np.array([0.004, 0.01, 0.012])
    v = np.array([reproject(plant.eyes, kin.point(np.radians(qi), local)) for qi in q])
    spoiled = v.copy()
    bad = rng.random(80) < 0.2
    for i in np.nonzero(bad)[0]:
        spoiled[i] = reproject(plant.eyes, kin.point(np.radians(q[i]), local) + rng.normal(0, 0.05, 3))
    exact = calibrate(kin, plant.eyes, q, v)
    assert np.linalg.norm(exact["offset_m"] - local) < 1e-4 and exact["frames"] == 80
    robust = calibrate(kin, plant.eyes, q, spoiled)
    assert np.linalg.norm(robust["offset_m"] - local) < 0.003
    with pytest.raises(ValueError):
        calibrate(kin, plant.eyes, q[:5], v[:5])


def test_triangulation_inverts_the_projection(plant):
    point = plant.place(GOAL).hand
    v = reproject(plant.eyes, point)
    assert np.allclose(triangulate(plant.eyes, v), point, atol=1e-6)


def test_bad_target_steps_are_reported_not_crashed_on(plant, small_model, goal_v, imitate_cfg, kin):
    _, net, norm, _ = small_model
    v = np.tile(goal_v, (6, 1))
    v[2] = np.nan  # lost in the demonstration
    v[3, 0] = 400.0  # leaves the left image (320 px wide)
    far = plant.place(GOAL).hand + np.array([0.0, 0.0, 0.0])
    far = kin.shoulder + 3 * (far - kin.shoulder)  # three times the hand's distance from the shoulder
    v[4] = reproject(plant.eyes, far)
    assert np.all(np.isfinite(v[4])) and np.all(v[4] > 0) and np.all(v[4, 0::2] < 320) and np.all(v[4, 1::2] < 240)
    target = Target("bad", "observed", np.arange(6), np.arange(6) / 4, v, START, "test")
    cart = CartesianController(kin, plant.eyes, imitate_cfg, 0.25, plant.dt_control)
    model = ModelController(net, norm, layout.mask_of(["q_prev", "v_t", "v_prev"]), "u_prev", plant.controls)
    for ctrl in (model, cart):
        run = run_target(plant, ctrl, target, imitate_cfg, reach=cart.reach)
        status = [r["status"] for r in run.rows]
        assert status[1:4] == ["skipped:lost", "skipped:out_of_image", "skipped:out_of_reach"], status
        assert status[0] in ("ok", "lost") and status[4] in ("ok", "lost")
        assert np.allclose([run.rows[i]["u"] for i in (1, 2, 3)], 0.0)  # the arm held still
        assert run.stopped is None


def test_a_run_of_skipped_steps_stops_the_run_with_its_reason(plant, imitate_cfg, kin, goal_v):
    v = np.full((imitate_cfg.max_skipped + 5, 4), np.nan)
    v[0] = goal_v
    cart = CartesianController(kin, plant.eyes, imitate_cfg, 0.25, plant.dt_control)
    n = len(v)
    run = run_target(plant, cart, Target("gone", "observed", np.arange(n), np.arange(n) / 4, v, START, "t"),
                     imitate_cfg, reach=cart.reach)
    assert len(run.rows) == imitate_cfg.max_skipped
    assert run.stopped and "lost" in run.stopped


def test_commands_saturate_at_the_speed_and_joint_limits(plant):
    lo, hi = plant.limits[:, 0], plant.limits[:, 1]
    near_top = hi - np.array([0.5, 0.5, 0.5, 0.5])
    plant.place(near_top)
    sent, _ = plant.act(lambda c, q: np.full(4, 1000.0))
    assert np.all(sent <= (hi - near_top) / plant.dt_control + 1e-6)  # stops at the joint limits
    plant.place(START)
    sent, _ = plant.act(lambda c, q: np.array([-1000.0, 1000.0, -1000.0, 1000.0]))
    assert np.allclose(np.abs(sent), plant.speed_limit)  # the speed limit of babbling
    for _ in range(6):  # keep pushing: the joints stay inside the box
        plant.act(lambda c, q: np.array([-1000.0, 1000.0, -1000.0, 1000.0]))
    q = plant.observe().q
    assert np.all(q >= lo - 1.0) and np.all(q <= hi + 1.0)


def test_saturated_updates_are_counted_by_their_cause(plant):
    plant.place(START)
    plant.act(lambda c, q: np.full(4, 5.0))  # slow, inside the box: nothing clipped
    assert plant.clipped == 0 and plant.clipped_speed == 0
    plant.act(lambda c, q: np.full(4, 100.0))  # above the 60 deg/s limit: every update
    assert plant.clipped == plant.controls and plant.clipped_speed == plant.controls
    plant.place(plant.limits[:, 1] - 0.2)
    plant.act(lambda c, q: np.full(4, 20.0))  # slow but into the box's wall: the box only
    assert plant.clipped == plant.controls and plant.clipped_speed == 0


def test_the_model_sees_only_q_prev_v_t_and_v_prev(plant, small_model):
    _, net, norm, _ = small_model
    mask = layout.mask_of(["q_prev", "v_t", "v_prev"])
    ctrl = ModelController(net, norm, mask, "u_prev", plant.controls)
    obs = plant.place(START)
    target = obs.v + np.array([5.0, -5.0, 5.0, -5.0])
    ctrl.plan(obs, target, obs.v)
    x = ctrl.last_input
    assert np.all(x[~mask] == layout.MISSING)
    expected = np.full(layout.DIM, np.nan)
    expected[layout.BLOCKS["q_prev"].slice] = obs.q
    expected[layout.BLOCKS["v_prev"].slice] = obs.v
    expected[layout.BLOCKS["v_t"].slice] = target
    with np.errstate(invalid="ignore"):
        assert np.allclose(x[mask], norm.normalise(expected)[mask])
    assert set(layout.CHANNELS[i].split(".")[0] for i in np.nonzero(mask)[0]) == {"q_prev", "v_t", "v_prev"}


def test_a_case_the_loop_cannot_fill_is_a_param_error():
    with pytest.raises(ParamError, match="u_prev"):
        check_case(["q_prev", "v_t", "v_prev", "u_prev"])
    with pytest.raises(ParamError, match="v_t"):
        check_case(["q_prev", "v_prev"])


@pytest.mark.parametrize("command", ["u_t", "ramp"])
def test_every_command_choice_runs_and_is_saturated(plant, small_model, goal_v, imitate_cfg, command):
    _, net, norm, _ = small_model
    ctrl = ModelController(net, norm, layout.mask_of(["q_prev", "v_t", "v_prev"]), command, plant.controls)
    run = run_target(plant, ctrl, constant_target(goal_v, 3), imitate_cfg)
    u = np.array([r["u"] for r in run.rows])
    assert len(run.rows) == 3 and np.all(np.abs(u) <= plant.speed_limit + 1e-9)
    a, b = (ctrl.commands(plant.observe().q, goal_v, goal_v)[k] for k in ("u_prev", "u_t"))
    profile, _, _ = ctrl.plan(plant.observe(), goal_v, goal_v)
    expect_first = b if command == "u_t" else a
    assert np.allclose(profile(0, None), expect_first)


@pytest.mark.parametrize("command", ["u_prev", "u_t", "ramp"])
def test_the_command_gain_scales_the_models_command(plant, small_model, command):
    _, net, norm, _ = small_model
    mask = layout.mask_of(["q_prev", "v_t", "v_prev"])
    obs = plant.place(START)
    target = obs.v + np.array([5.0, -5.0, 5.0, -5.0])
    one, _, u = ModelController(net, norm, mask, command, plant.controls).plan(obs, target, obs.v)
    two, _, u2 = ModelController(net, norm, mask, command, plant.controls, gain=2.0).plan(obs, target, obs.v)
    assert np.allclose(u["u_prev"], u2["u_prev"])  # the model's output is the same ...
    assert np.any(np.abs(one(0, obs.q)) > 0.1)
    for c in (0, 5, 9):
        assert np.allclose(two(c, obs.q), 2.0 * one(c, obs.q))  # ... the command sent is scaled


FORWARD = ["q_prev", "v_prev", "p_prev", "s_prev", "u_prev"]  # params.yaml's cases.previous_only


def test_refining_brings_the_forward_models_prediction_onto_the_target(plant, small_model):
    """imitate.refine: Gauss-Newton steps on the inverse's command with the model's own forward
    case: the refined command's predicted v_t is nearer the target than the inverse's, and it is
    the command sent (gain 1); refine 0 sends the inverse's command as it comes. (The small
    model's forward case is poor: measured 26.1 -> 24.3 px; the steering model's, 4.9 -> 3.9 px,
    takes minutes to train on a busy machine.)"""
    _, net, norm, _ = small_model
    mask = layout.mask_of(["q_prev", "v_t", "v_prev"])
    obs = plant.place(START)
    target = obs.v + np.array([6.0, -6.0, 6.0, -6.0])
    plain = ModelController(net, norm, mask, "u_prev", plant.controls)
    sent0, _, u0 = plain.plan(obs, target, obs.v)
    assert np.allclose(sent0(0, obs.q), u0["u_prev"]) and "u_inverse" not in u0
    ctrl = ModelController(net, norm, mask, "u_prev", plant.controls, refine=3,
                           forward_mask=layout.mask_of(FORWARD), senses=lambda: plant.senses(76))
    sent, _, u = ctrl.plan(obs, target, obs.v)
    assert np.allclose(u["u_inverse"], u0["u_prev"])  # the inverse's command, then refined
    assert np.allclose(sent(0, obs.q), u["u_prev"]) and not np.allclose(u["u_prev"], u0["u_prev"])
    before = np.linalg.norm(ctrl.forward(obs.q, obs.v, u0["u_prev"])[0] - target)
    after = np.linalg.norm(ctrl.forward(obs.q, obs.v, u["u_prev"])[0] - target)
    assert after < before - 1.0, (before, after)


def test_refining_needs_a_forward_case_the_loop_can_fill():
    from pipeline import params as P
    from pipeline.control.loop import forward_case
    prm = P.load("params.yaml")
    assert forward_case(prm, 0) is None
    assert np.array_equal(forward_case(prm, 3), layout.mask_of(FORWARD))
    bad = dataclasses.replace(prm, cases={k: v for k, v in prm.cases.items() if k != "previous_only"})
    with pytest.raises(ParamError, match="cases.previous_only"):
        forward_case(bad, 3)
    with pytest.raises(ValueError, match="forward"):
        ModelController(None, None, layout.mask_of(["q_prev", "v_t", "v_prev"]), "u_prev", 10, refine=2)


@pytest.mark.parametrize("value", [-1, 21, 1.5, "three"])
def test_a_bad_refine_is_a_param_error_naming_it(value):
    from pipeline.control.config import from_params
    with pytest.raises(ParamError, match="imitate.refine"):
        from_params({"imitate": {"refine": value}})
    assert from_params({"imitate": {"refine": 3}}).refine == 3 and from_params({}).refine == 0


def test_the_posture_memory_recalls_the_babbled_posture_on_the_robots_branch():
    """Of the frames nearest the target in v, the posture nearest the robot's: two babbled
    postures that saw the same v (the arm's redundancy) are told apart by q; a nearer v wins
    over a farther one at the same q; incomplete rows are left out; bad shapes are named."""
    from pipeline.control.loop import PostureMemory
    q = np.array([[-30.0, 30, 0, 50], [-40.0, 40, 5, 45], [-30.0, 30, 0, 50], [np.nan, 0, 0, 0]])
    v = np.array([[100.0, 100, 90, 100], [100.0, 100, 90, 100], [140.0, 120, 130, 120], [100.0, 100, 90, 100]])
    mem = PostureMemory(q, v, neighbours=2)
    assert len(mem.q) == 3
    assert np.array_equal(mem.recall([-31.0, 31, 0, 50], [100, 100, 90, 100]), q[0])
    assert np.array_equal(mem.recall([-41.0, 39, 5, 45], [100, 100, 90, 100]), q[1])
    assert np.array_equal(PostureMemory(q, v, 1).recall([-30.0, 30, 0, 50], [139, 120, 130, 120]), q[2])
    with pytest.raises(ValueError, match="N x 4 tracked px"):
        PostureMemory(q, v[:, :2])


def test_the_posture_memorys_local_fit_interpolates_between_babbled_frames():
    """imitate.posture_fit: on frames whose posture is an affine map of what the eyes saw, the
    local linear fit through the lowest-cost frames recalls the posture of a target between
    them (the nearest frame is off by the frames' spacing), the fit on the robot's branch when
    two branches saw the same v; with pressed notes it fits that note's frames; a negative fit
    or ridge is named."""
    from pipeline.control.loop import PostureMemory
    rng = np.random.default_rng(0)
    a = np.array([[0.5, 0.1, 0.2, 0.0], [0.0, -0.4, 0.1, 0.3], [0.2, 0.0, 0.3, -0.1], [-0.1, 0.2, 0.0, 0.4]])
    v = rng.uniform(100, 140, (400, 4))
    q = (v - 120) @ a.T + np.array([-30.0, 30, 0, 50])
    other = q + np.array([0.0, 0.0, 40.0, 0.0])  # the other branch: the same v, another posture
    qs, vs = np.vstack([q, other]), np.vstack([v, v])
    target = np.array([121.3, 118.7, 124.2, 119.1])
    truth = (target - 120) @ a.T + np.array([-30.0, 30, 0, 50])
    near = PostureMemory(qs, vs, neighbours=30).recall(truth + 0.5, target)
    fit = PostureMemory(qs, vs, neighbours=30, fit=12, ridge=0.0).recall(truth + 0.5, target)
    assert np.abs(fit - truth).max() < 1e-6 < 0.1 < np.abs(near - truth).max(), (fit, near, truth)
    fit_other = PostureMemory(qs, vs, neighbours=60, fit=12, ridge=0.0).recall(truth + [0, 0, 40, 0], target)
    assert np.abs(fit_other - truth - [0, 0, 40, 0]).max() < 1e-6
    pressed = np.where(np.arange(len(qs)) % 2 == 0, 60, -1)
    held = PostureMemory(qs, vs, neighbours=30, pressed=pressed, fit=12, ridge=0.0).recall(truth, target, 60)
    assert np.abs(held - truth).max() < 1e-6
    shrunk = PostureMemory(qs, vs, neighbours=30, fit=12, ridge=1e6).recall(truth, target)
    assert np.abs(shrunk - truth).max() > 1e-3  # a slope held at zero: the mean of the fitted frames
    for bad in ({"fit": -1}, {"ridge": -0.5}):
        with pytest.raises(ValueError, match="fit >= 0 frames and ridge >= 0"):
            PostureMemory(qs, vs, **bad)


def test_a_hand_stalled_in_contact_below_the_target_is_lifted_before_it_goes_on():
    """imitate.unpin (loop.Unpin): a joint that asked more than 2 deg in a sample and moved less
    than 30 % of it, while touching, is a stall; not touching, a small command or a joint that
    moved is none. A stalled hand lower than the target is aimed at its own x and the target's y
    (at least 6 px above itself) until it is free (no touch), as high as the target or 10 steps
    have passed; a
    stalled hand above the target (a key pressed to the bottom) is aimed at the target."""
    from pipeline.control.loop import Unpin
    assert Unpin.stalled([0, 10, 0, 0], [0.1, 0.5, 0, 0], True)
    assert not Unpin.stalled([0, 10, 0, 0], [0.1, 0.5, 0, 0], False)
    assert not Unpin.stalled([0, 1.5, 0, 0], [0, 0, 0, 0], True)
    assert not Unpin.stalled([0, 10, 0, 0], [0, 5, 0, 0], True)
    target = np.array([120.0, 140, 110, 142])
    hand = np.array([100.0, 155, 95, 157])
    un = Unpin()
    assert un.aim(hand, target, stalled=False) is None
    aim = un.aim(hand, target, stalled=True)
    assert np.allclose(aim, [100, 140, 95, 142])
    near = np.array([100.0, 144, 95, 146])
    assert np.allclose(un.aim(near, target, stalled=False), [100, 138, 95, 140])  # still lifting: 6 px above the hand
    assert un.aim(np.array([100.0, 139, 95, 141]), target, stalled=False) is None  # as high as the target: go on
    un = Unpin()
    assert un.aim(hand, target, stalled=True) is not None
    assert un.aim(hand, target, stalled=False, touching=False) is None  # free of the contact: go on
    un = Unpin()
    aims = [un.aim(hand, target, stalled=(i == 0)) for i in range(Unpin.MAX_STEPS + 2)]
    assert all(a is not None for a in aims[:Unpin.MAX_STEPS]) and aims[Unpin.MAX_STEPS] is None
    pressed = np.array([120.0, 141, 110, 143])  # at the target's height, stalled on the key bed
    assert Unpin().aim(pressed, np.array([120.0, 145, 110, 147]), stalled=True) is None


def test_the_posture_prior_pulls_the_refined_command_towards_the_remembered_posture(plant, small_model):
    """imitate.posture_prior: with the same forward model and target, the refined command ends
    the sample nearer the remembered posture the larger the prior, and refine_start memory
    starts the refinement from that posture's command; a refined command stays inside the
    babbled command range (normalisation's u_prev), at its edge for a target no babbled
    command reaches; the memory reference sends the arm to the posture in one sample. A prior
    without a memory is an error."""
    from pipeline.control.loop import MemoryController, PostureMemory
    _, net, norm, _ = small_model
    mask = layout.mask_of(["q_prev", "v_t", "v_prev"])
    obs = plant.place(START)
    target = obs.v + np.array([6.0, -6.0, 6.0, -6.0])
    q_mem = START + np.array([1.0, -1.0, 1.0, 1.5])  # 4-6 deg/s for a sample: inside the babbled command range
    mem = PostureMemory(q_mem[None], target[None])
    period = plant.controls * plant.dt_control
    far = []
    for prior in (0.0, 5.0, 500.0):
        ctrl = ModelController(net, norm, mask, "u_prev", plant.controls, refine=3, forward_mask=layout.mask_of(FORWARD),
                               senses=lambda: plant.senses(76), memory=mem, prior=prior, period=period)
        _, _, u = ctrl.plan(obs, target, obs.v)
        far.append(float(np.linalg.norm(obs.q + period * u["u_prev"] - q_mem)))
    assert far[0] > far[1] > far[2] and far[2] < 0.2 * far[0], far
    ctrl = ModelController(net, norm, mask, "u_prev", plant.controls, refine=1, forward_mask=layout.mask_of(FORWARD),
                           senses=lambda: plant.senses(76), memory=mem, start="memory", period=period)
    ctrl.REFINE_DAMPING = 1e9  # a refinement step that cannot move: the command is the start's
    _, _, u = ctrl.plan(obs, target, obs.v)
    assert np.allclose(u["u_prev"], (q_mem - obs.q) / period, atol=1e-3)
    far_target = obs.v + np.array([80.0, -80.0, 80.0, -80.0])  # asks more than any babbled command
    ctrl = ModelController(net, norm, mask, "u_prev", plant.controls, refine=3, forward_mask=layout.mask_of(FORWARD),
                           senses=lambda: plant.senses(76))
    _, _, u = ctrl.plan(obs, far_target, obs.v)
    lo, hi = ctrl.u_range
    assert np.all(u["u_prev"] >= lo - 1e-9) and np.all(u["u_prev"] <= hi + 1e-9) and np.any(np.isclose(u["u_prev"], lo) | np.isclose(u["u_prev"], hi))
    sent, _, info = MemoryController(mem, period).plan(obs, target, obs.v)
    assert np.allclose(sent(0, obs.q), (q_mem - obs.q) / period)
    with pytest.raises(ValueError, match="posture memory"):
        ModelController(net, norm, mask, "u_prev", plant.controls, refine=3, forward_mask=layout.mask_of(FORWARD),
                        senses=lambda: plant.senses(76), prior=1.0)


@pytest.mark.parametrize("bad, key", [({"posture_prior": -1}, "posture_prior"), ({"posture_prior": 2.0}, "posture_prior"),
                                      ({"refine": 3, "refine_start": "oracle"}, "refine_start"),
                                      ({"refine": 3, "posture_neighbours": 0}, "posture_neighbours"),
                                      ({"refine": 3, "posture_fit": 31}, "posture_fit"),
                                      ({"refine": 3, "posture_fit": 2.5}, "posture_fit"),
                                      ({"refine": 3, "posture_ridge": -1}, "posture_ridge"),
                                      ({"unpin": "yes"}, "unpin")])
def test_a_bad_posture_prior_is_a_param_error_naming_it(bad, key):
    from pipeline.control.config import from_params
    with pytest.raises(ParamError, match=f"imitate.{key}"):
        from_params({"imitate": bad})


def test_a_heard_note_recalls_only_postures_that_held_it_down():
    """PostureMemory with pressed notes: with no note heard, the nearest babbled posture;
    hearing a note, the nearest of the postures that held that note down, even when another
    frame saw the hand nearer the target; a note never pressed is a KeyError naming it; a
    pressed list of the wrong length is named."""
    from pipeline.control.loop import PostureMemory
    q = np.array([[-30.0, 30, 0, 50], [-32.0, 28, 2, 52], [-35.0, 25, 0, 55]])
    v = np.array([[100.0, 100, 90, 100], [101.0, 103, 91, 103], [110.0, 110, 100, 110]])
    mem = PostureMemory(q, v, neighbours=5, pressed=[-1, 62, 60])
    assert mem.notes == [60, 62]
    target = [100.0, 100, 90, 100]
    assert np.array_equal(mem.recall(q[0], target), q[0])
    assert np.array_equal(mem.recall(q[0], target, 62), q[1])
    assert np.array_equal(mem.recall(q[0], target, 60), q[2])
    with pytest.raises(KeyError, match="MIDI note 64"):
        mem.recall(q[0], target, 64)
    with pytest.raises(ValueError, match="one per frame"):
        PostureMemory(q, v, pressed=[-1, 62])


def test_the_loop_tells_the_controller_the_note_heard_in_each_step(plant, imitate_cfg):
    """run_target hands the target's heard notes to a controller that hears, step by step, and
    heard_steps puts a note-on in the step whose interval (t[k-1], t[k]] holds it."""
    from pipeline.control.targets import Target, heard_steps
    heard = heard_steps(np.arange(6) * 0.25, [(0.0, 60), (0.3, 62), (0.45, 60), (1.2, 64), (9.0, 65)])
    assert heard.tolist() == [-1, -1, 60, -1, -1, 64]  # of two in a step the later; 0.0 before the first step, 9.0 after the last
    got = []

    class Listener:
        name = "listener"

        def hear(self, note):
            got.append(note)

        def plan(self, obs, v_target, v_prev):
            return hold, None, {}

    obs = plant.place(START)
    tgt = Target("t", "observed", np.arange(6), np.arange(6) * 0.25, np.repeat(obs.v[None], 6, 0), START, "test",
                 [62, 64], heard)
    run_target(plant, Listener(), tgt, imitate_cfg)
    assert got == [-1, 60, -1, -1, 64]


def test_hear_notes_needs_the_posture_memory():
    from pipeline.control.config import from_params
    with pytest.raises(ParamError, match="imitate.hear_notes"):
        from_params({"imitate": {"hear_notes": True}})
    with pytest.raises(ParamError, match="imitate.hear_notes"):
        from_params({"imitate": {"refine": 3, "posture_prior": 5.0, "hear_notes": "yes"}})
    assert from_params({"imitate": {"refine": 3, "posture_prior": 5.0, "hear_notes": True}}).hear_notes


def test_a_heard_note_pulls_the_refined_command_to_the_posture_that_pressed_it(plant, small_model):
    """ModelController.hear: in a step that hears a note, the posture prior (at press_prior's
    weight) pulls towards the babbled posture that held that note down, not the one nearest the
    target; the next step, hearing nothing, pulls back to the nearest. refine_bound: speed cuts
    each refined command at the arm's speed limit instead of the babbled range."""
    from pipeline.control.loop import PostureMemory
    _, net, norm, _ = small_model
    mask = layout.mask_of(["q_prev", "v_t", "v_prev"])
    obs = plant.place(START)
    target = obs.v + np.array([4.0, -4.0, 4.0, -4.0])
    q_near, q_press = START + np.array([1.0, -1.0, 1.0, 1.0]), START + np.array([-1.0, 1.5, -1.0, 2.0])
    mem = PostureMemory(np.stack([q_near, q_press]), np.stack([target, target + 3.0]), neighbours=2, pressed=[-1, 62])
    period = plant.controls * plant.dt_control
    ctrl = ModelController(net, norm, mask, "u_prev", plant.controls, refine=3, forward_mask=layout.mask_of(FORWARD),
                           senses=lambda: plant.senses(76), memory=mem, prior=5.0, period=period, press_prior=500.0,
                           bound=plant.speed_limit)
    assert np.allclose(ctrl.u_range[1], plant.speed_limit) and np.allclose(ctrl.u_range[0], -plant.speed_limit)
    ends = {}
    for note in (62, -1):
        ctrl.hear(note)
        _, _, u = ctrl.plan(obs, target, obs.v)
        ends[note] = obs.q + period * u["u_prev"]
    assert np.linalg.norm(ends[62] - q_press) < 0.3 * np.linalg.norm(ends[-1] - q_press)
    assert np.linalg.norm(ends[-1] - q_near) < np.linalg.norm(ends[-1] - q_press)
    deaf = ModelController(net, norm, mask, "u_prev", plant.controls, refine=3, forward_mask=layout.mask_of(FORWARD),
                           senses=lambda: plant.senses(76), memory=PostureMemory(q_near[None], target[None]), prior=5.0,
                           period=period)
    deaf.hear(62)
    assert deaf.heard == -1  # a memory without notes: the note is not heard


@pytest.mark.parametrize("bad, key", [({"refine_bound": "joint"}, "refine_bound"), ({"press_prior": -1}, "press_prior"),
                                      ({"press_prior": "high"}, "press_prior")])
def test_a_bad_refine_bound_or_press_prior_is_a_param_error_naming_it(bad, key):
    from pipeline.control.config import from_params
    with pytest.raises(ParamError, match=f"imitate.{key}"):
        from_params({"imitate": {"refine": 3, "posture_prior": 5.0, **bad}})


def test_where_the_forward_case_doubts_itself_the_posture_prior_leads(plant, small_model):
    """imitate.trust_std: the forward case's term (and its step's damping) weighs (trust_std /
    its predicted std)^2 where that std is larger. A trust_std far under any predicted std
    leaves the prior alone: the command is the remembered posture's; one far over it changes
    nothing against no weighting."""
    from pipeline.control.loop import PostureMemory
    _, net, norm, _ = small_model
    mask = layout.mask_of(["q_prev", "v_t", "v_prev"])
    obs = plant.place(START)
    target = obs.v + np.array([6.0, -6.0, 6.0, -6.0])
    q_mem = START + np.array([1.0, -1.0, 1.0, 1.5])
    mem = PostureMemory(q_mem[None], target[None])
    period = plant.controls * plant.dt_control
    make = lambda trust: ModelController(net, norm, mask, "u_prev", plant.controls, refine=3,  # noqa: E731
                                         forward_mask=layout.mask_of(FORWARD), senses=lambda: plant.senses(76),
                                         memory=mem, prior=5.0, period=period, bound=plant.speed_limit, trust_std=trust)
    _, _, doubt = make(1e-9).plan(obs, target, obs.v)
    assert np.allclose(doubt["u_prev"], (q_mem - obs.q) / period, atol=1e-3)
    _, _, sure = make(1e9).plan(obs, target, obs.v)
    _, _, plain = make(None).plan(obs, target, obs.v)
    assert np.allclose(sure["u_prev"], plain["u_prev"]) and not np.allclose(plain["u_prev"], doubt["u_prev"], atol=1e-2)
    from pipeline.control.config import from_params
    for bad in (0, -1.0, "px"):
        with pytest.raises(ParamError, match="imitate.trust_std"):
            from_params({"imitate": {"refine": 3, "posture_prior": 5.0, "trust_std": bad}})
