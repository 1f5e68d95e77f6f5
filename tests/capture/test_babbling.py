import numpy as np
import pytest

from pipeline.capture.babbling import Babbler, clip_to_limits


@pytest.mark.parametrize("sine, peak", [("half", 0.75), ("full", 0.375)])
def test_each_cycle_starts_and_ends_at_zero_velocity(sine, peak):
    b = Babbler(20.0, 1.5, np.random.default_rng(0), sine)
    for cycle in range(5):
        start = b.command(cycle * 1.5)
        assert np.allclose(start, 0.0)
        top = b.command(cycle * 1.5 + peak)  # the sine's crest: the cycle's amplitudes
        assert np.all(np.abs(top) <= 20.0) and np.all(np.abs(top) > 0)
        assert np.allclose(b.command(cycle * 1.5 + 1.5 - 1e-9), 0.0, atol=1e-6)


def test_a_full_sine_brings_the_joint_back_and_a_half_sine_moves_it_one_way():
    dt = 0.001
    ts = np.arange(0, 1.5, dt)
    full = Babbler(20.0, 1.5, np.random.default_rng(3), "full")
    half = Babbler(20.0, 1.5, np.random.default_rng(3), "half")
    moved_full = sum(full.command(t) for t in ts) * dt
    moved_half = sum(half.command(t) for t in ts) * dt
    a = half.amplitudes  # the same draw for both
    assert np.allclose(moved_full, 0.0, atol=1e-2)
    assert np.allclose(moved_half, 2 * a * 1.5 / np.pi, rtol=1e-2)
    with pytest.raises(ValueError, match="sine"):
        Babbler(20.0, 1.5, np.random.default_rng(0), "square")


def test_amplitudes_are_drawn_per_cycle_from_the_seed():
    a = [Babbler(20.0, 1.5, np.random.default_rng(7)).command(t) for t in (0.3, 2.0)]
    b = [Babbler(20.0, 1.5, np.random.default_rng(7)).command(t) for t in (0.3, 2.0)]
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_clipping_keeps_one_control_period_inside_the_limits():
    limits = np.array([[-60, -15], [15, 55], [-15, 35], [25, 85]], dtype=float)
    q = np.array([-15.2, 30, 34.9, 25.0])
    u, clipped = clip_to_limits(np.array([20.0, 5.0, 20.0, -20.0]), q, limits, 0.025)
    assert clipped.tolist() == [True, False, True, True]
    assert np.all(q + u * 0.025 <= limits[:, 1] + 1e-9) and np.all(q + u * 0.025 >= limits[:, 0] - 1e-9)


def test_a_joint_past_its_limit_is_sent_back_no_faster_than_the_speed_limit():
    limits = np.array([[-60, -15], [15, 55], [-15, 35], [25, 85]], dtype=float)
    q = np.array([-14.9, 30, 30, 22.0])  # overshot high on the first joint, low on the last
    u, clipped = clip_to_limits(np.array([10.0, 0.0, 0.0, -10.0]), q, limits, 0.025, 60.0)
    assert np.isclose(u[0], -0.1 / 0.025) and u[3] == 60.0 and clipped[0] and clipped[3]


LIMITS = np.array([[-45.0, -25.0], [25.0, 45.0], [-10.0, 10.0], [40.0, 60.0]])


def integrate(b: Babbler, q0, cycles: int, length: float, dt: float = 0.0005):
    """A perfect velocity-controlled joint: q += u dt; q at every cycle's end."""
    q, ends = np.array(q0, dtype=float), []
    steps = round(length / dt)
    for c in range(cycles):
        for i in range(steps):
            q = q + b.command(c * length + i * dt, q) * dt
        ends.append(q.copy())
    return np.array(ends)


def test_out_and_back_goes_home_and_out_in_turn():
    home = [1.0, 0.5, 0.5, 0.0]  # high limit, middle, middle, low limit
    b = Babbler(40.0, 2.5, np.random.default_rng(1), "half", "out_and_back", LIMITS, home, (0.45, 1.0))
    ends = integrate(b, [-35.0, 35.0, 0.0, 50.0], 12, 2.5)
    home_deg = np.array([-25.0, 35.0, 0.0, 40.0])
    assert np.allclose(ends[0::2], home_deg, atol=0.05)  # even cycles: home
    out = ends[1::2]
    # a joint homed at a limit goes towards the other one, 45-100 % of the way
    assert np.all((out[:, 0] <= -25.0 - 0.45 * 20 + 0.05) & (out[:, 0] >= -45.0 - 0.05))
    assert np.all((out[:, 3] >= 40.0 + 0.45 * 20 - 0.05) & (out[:, 3] <= 60.0 + 0.05))
    # a joint homed in the middle goes to either side, 45-100 % of the way to that end
    away = np.abs(out[:, 1:3] - home_deg[1:3])
    assert np.all((away >= 0.45 * 10 - 0.05) & (away <= 10.0 + 0.05))
    assert (out[:, 1] > 35.0).any() and (out[:, 1] < 35.0).any()


def test_out_and_back_caps_the_amplitude_and_needs_a_half_sine():
    b = Babbler(3.0, 2.5, np.random.default_rng(0), "half", "out_and_back", LIMITS, [1, 0.5, 0.5, 1], (1.0, 1.0))
    peaks = [np.abs(b.command(c * 2.5 + 1.25, [-45.0, 25.0, -10.0, 40.0])) for c in range(4)]
    assert np.all(np.array(peaks) <= 3.0 + 1e-12) and np.isclose(np.max(peaks), 3.0)
    with pytest.raises(ValueError, match="half"):
        Babbler(3.0, 2.5, np.random.default_rng(0), "full", "out_and_back", LIMITS, [1, 0.5, 0.5, 1])
    with pytest.raises(ValueError, match="positions"):
        Babbler(3.0, 2.5, np.random.default_rng(0), "half", "out_and_back", LIMITS, [1, 0.5, 0.5, 1]).command(0.1)
