"""Delay wrappers (seed S0): DelayedAction against an unwrapped world fed the shifted commands, and the
tele-operation link against hand-counted message timings."""

from __future__ import annotations

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu.kinematics import wrap_angle_float
from rlnav_edu.lidar import Lidar
from rlnav_edu.maps import parse_ascii_map
from rlnav_edu.worlds.nav import NavWorld
from rlnav_edu.worlds.wrappers import TELEOP_MODES, DelayedAction, LinkOutages, TeleopLink

# 10 m x 10 m empty box, one-cell (0.2 m) walls: the free interior is [0.2, 9.8]^2
BOX = parse_ascii_map("resolution: 0.2\n\n" + "\n".join(
    ["#" * 50] + ["#" + "." * 48 + "#" for _ in range(48)] + ["#" * 50]), name="box")

#: A hand-written S0 command sequence (eq. 8 order: 0 front, 1 back, 2 left, 3 right, 4-7 arcs).
SEQUENCE = [0, 0, 4, 4, 2, 0, 5, 1, 3, 0, 0, 6, 7, 2, 2, 0, 4, 5, 0, 1, 0, 0, 3, 4]


def room(**kwargs) -> NavWorld:
    """The bundled room with a noisy LiDAR, so the world's random stream must stay in step too."""
    return NavWorld("room", actions="s0", lidar=Lidar.turtlebot3(noise_std=0.01), start=(1.0, 4.0, -0.3),
                    goal=(4.0, 4.2), **kwargs)


def box(**kwargs) -> NavWorld:
    return NavWorld(BOX, actions="s0", start=(1.0, 1.0, 0.0), goal=(8.0, 7.0), max_steps=400, **kwargs)


def check_wrapped(env: gym.Env) -> None:
    """check_env with warnings as errors, except the one saying that the env is wrapped."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*is different from the unwrapped version.*")
        check_env(env, skip_render_check=True)


def rollout(env: gym.Env, actions, seed: int = 0):
    obs, info = env.reset(seed=seed)
    trace = [(obs, info)]
    for action in actions:
        trace.append(env.step(action))
    return trace


# ====================================================================== DelayedAction
@pytest.mark.parametrize("k, initial", [(1, 0), (3, 2), (5, 7)])
def test_each_command_is_applied_exactly_k_steps_late(k, initial):
    delayed = rollout(DelayedAction(room(), k, initial_action=initial), SEQUENCE)
    shifted = [initial] * k + SEQUENCE[:-k]        # what reaches the motors
    reference = rollout(room(), shifted)
    np.testing.assert_array_equal(delayed[0][0], reference[0][0])
    assert delayed[0][1]["pending_actions"] == (initial,) * k
    queue = [initial] * k + SEQUENCE
    for t, (got, want) in enumerate(zip(delayed[1:], reference[1:])):
        np.testing.assert_array_equal(got[0], want[0])
        assert got[1:4] == want[1:4]
        np.testing.assert_array_equal(got[4]["pose"], want[4]["pose"])
        pending = got[4]["pending_actions"]
        assert pending == tuple(queue[t + 1:t + 1 + k]) and all(type(a) is int for a in pending)


def test_zero_delay_is_the_inner_env_bit_for_bit():
    wrapped = rollout(DelayedAction(room(), 0), SEQUENCE)
    reference = rollout(room(), SEQUENCE)
    for got, want in zip(wrapped, reference):
        got_info, want_info = got[-1], want[-1]
        assert got_info.pop("pending_actions") == ()
        assert got_info.keys() == want_info.keys()
        for key in want_info:
            np.testing.assert_array_equal(got_info[key], want_info[key])
        np.testing.assert_array_equal(got[0], want[0])
        assert got[1:-1] == want[1:-1]
    env = DelayedAction(room(), 0, augment=True)
    assert env.observation_space == room().observation_space


def test_augmented_observation_holds_the_queue_one_hot_oldest_first():
    k, n = 3, 8
    inner = room()
    env = DelayedAction(room(), k, initial_action=1, augment=True)
    d = inner.observation_space.shape[0]
    space = env.observation_space
    assert space.shape == (d + k * n,) and space.dtype == np.float32
    np.testing.assert_array_equal(space.low[:d], inner.observation_space.low)
    np.testing.assert_array_equal(space.high[:d], inner.observation_space.high)
    assert np.all(space.low[d:] == 0) and np.all(space.high[d:] == 1)
    trace = rollout(env, SEQUENCE)
    reference = rollout(room(), [1] * k + SEQUENCE[:-k])
    for (obs, *_, info), want in zip(trace, reference):
        assert space.contains(obs)
        np.testing.assert_array_equal(obs[:d], want[0])
        one_hot = obs[d:].reshape(k, n)
        np.testing.assert_array_equal(one_hot, np.eye(n, dtype=np.float32)[list(info["pending_actions"])])
    # after the hand-written steps the queue is the last k commands, oldest first
    assert trace[-1][-1]["pending_actions"] == tuple(SEQUENCE[-k:])


def test_without_augmentation_the_observation_does_not_show_the_queue():
    # Two histories that end in the same observation but hold different queues move differently:
    # the observation alone is not a Markov state; the augmented one tells them apart.
    a = DelayedAction(room(), 2, augment=True)
    b = DelayedAction(room(), 2, augment=True)
    a.reset(seed=0)
    b.reset(seed=0)
    obs_a, *_ = a.step(0)
    obs_b, *_ = b.step(4)
    d = room().observation_space.shape[0]
    np.testing.assert_array_equal(obs_a[:d], obs_b[:d])           # the world has not moved yet
    assert not np.array_equal(obs_a[d:], obs_b[d:])
    for _ in range(2):
        obs_a, *_ = a.step(2)
        obs_b, *_ = b.step(2)
    assert not np.array_equal(obs_a[:d], obs_b[:d])


@pytest.mark.parametrize("delay", [-1, 1.5, 2.0, True, False, "2", None])
def test_bad_delay_is_a_value_error(delay):
    with pytest.raises(ValueError, match="delay_steps must be an int >= 0"):
        DelayedAction(room(), delay)


def test_bad_initial_action_bad_action_and_bad_spaces():
    with pytest.raises(ValueError, match=r"initial_action: action 8 is not in Discrete\(8\)"):
        DelayedAction(room(), 2, initial_action=8)
    with pytest.raises(ValueError, match="initial_action"):
        DelayedAction(room(), 2, initial_action=True)
    env = DelayedAction(room(), 2)
    env.reset(seed=0)
    for action in (-1, 8, 1.0, None):
        with pytest.raises(ValueError, match=r"DelayedAction.step: action .* is not in Discrete\(8\)"):
            env.step(action)
    env.step(np.int64(3))
    env.step(np.array(4))
    assert env.pending_actions == (3, 4)
    with pytest.raises(TypeError, match="needs a 1-D Box observation space"):
        DelayedAction(gym.make("rlnav_edu/CliffWalking-v0"), 2, augment=True)
    with pytest.raises(TypeError, match="needs a Discrete action space"):
        DelayedAction(gym.make("Pendulum-v1"), 2)


@pytest.mark.parametrize("augment", [False, True])
@pytest.mark.parametrize("k", [0, 2])
def test_check_env_passes_on_delayed_worlds(k, augment):
    check_wrapped(DelayedAction(gym.make("rlnav_edu/Nav-v0", actions="s0"), k, augment=augment))
    if not augment:
        check_wrapped(DelayedAction(gym.make("rlnav_edu/CliffWalking-v0"), k, initial_action=1))


def test_delayed_env_pickles_with_its_queue():
    env = DelayedAction(room(), 3, augment=True)
    env.reset(seed=1)
    env.step(5)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.pending_actions == env.pending_actions == (0, 0, 5)
    for action in (1, 2, 3):
        a, b = env.step(action), clone.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]


# ====================================================================== the link model
def test_outage_intervals_follow_the_model():
    model = LinkOutages(max_outage=15.0, min_outage=2.0, mean_gap=30.0)
    rng = np.random.default_rng(0)
    counts, durations = [], []
    for _ in range(400):
        outages = model.intervals(rng, 600.0)
        counts.append(len(outages))
        starts = np.array([s for s, _ in outages])
        ends = np.array([e for _, e in outages])
        assert np.all(starts < 600.0) and np.all(starts[1:] > ends[:-1])
        durations.extend(ends - starts)
    durations = np.array(durations)
    assert durations.min() >= 2.0 and durations.max() <= 15.0
    assert abs(durations.mean() - 8.5) < 0.2                       # uniform on [2, 15]
    # renewal process: one outage per mean_gap + mean duration = 38.5 s
    assert abs(np.mean(counts) - 600.0 / 38.5) < 0.5


def test_forced_first_outage_and_no_random_outages():
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    model = LinkOutages(max_outage=15.0, mean_gap=math.inf, first_at=5.0)
    assert model.intervals(rng, 100.0) == [(5.0, 20.0)]
    assert rng.bit_generator.state == state                        # nothing drawn
    up = model.draw(rng, 100, 0.25)
    assert up.dtype == bool and up.shape == (100,)
    np.testing.assert_array_equal(np.flatnonzero(~up), np.arange(20, 80))   # [5 s, 20 s) at 0.25 s
    assert LinkOutages(mean_gap=math.inf).draw(rng, 10, 0.25).all()
    assert LinkOutages(first_at=50.0, mean_gap=math.inf).intervals(rng, 50.0) == []
    forced = LinkOutages(first_at=0.0, mean_gap=10.0).intervals(np.random.default_rng(1), 300.0)
    assert forced[0] == (0.0, 15.0) and len(forced) > 1


def test_latency_in_steps_rounds_up_to_the_next_step():
    assert [LinkOutages(latency=x).latency_steps(0.25) for x in (0.0, 0.25, 0.3, 0.5, 1.0)] == [0, 1, 2, 2, 4]


@pytest.mark.parametrize("kwargs, match", [
    ({"max_outage": 0.5, "min_outage": 1.0}, "min_outage <= max_outage"),
    ({"min_outage": 0.0}, "0 < min_outage"),
    ({"max_outage": math.inf}, "max_outage < inf"),
    ({"mean_gap": 0.0}, "mean_gap must be > 0"),
    ({"latency": -0.1}, "latency must be a finite delay >= 0"),
    ({"latency": math.nan}, "latency must be a number"),
    ({"first_at": -1.0}, "first_at must be None or a time >= 0"),
    ({"max_outage": "15"}, "max_outage must be a number"),
])
def test_bad_link_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LinkOutages(**kwargs)


# ====================================================================== tele-operation
class GoToGoal:
    """A scripted operator on an empty map: turn towards the goal, then drive to it."""

    def __init__(self) -> None:
        self.calls = 0

    def reset(self, info) -> None:
        self.calls = 0

    def __call__(self, info) -> int:
        self.calls += 1
        x, y, theta = info["pose"]
        gx, gy = info["goal"]
        error = wrap_angle_float(math.atan2(gy - y, gx - x) - theta)
        if abs(error) > 0.4:
            return 2 if error > 0 else 3            # rotate in place
        if abs(error) > 0.1:
            return 4 if error > 0 else 5            # arc
        return 0


def drive_directly(env: NavWorld, operator, n_steps: int, latency_steps: int = 0, seed: int = 0):
    """The world driven by the operator with a perfect link: command at t from the state at t - 2λ."""
    obs, info = env.reset(seed=seed)
    operator.reset(info)
    states, trace = [info], []
    for t in range(n_steps):
        action = operator(states[max(t - 2 * latency_steps, 0)])
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs, reward, terminated, truncated, info, action))
        states.append(info)
        if terminated or truncated:
            break
    return trace


def drive_link(env: TeleopLink, n_steps: int, policy=lambda t: 1, seed: int = 0):
    env.reset(seed=seed)
    trace = []
    for t in range(n_steps):
        step = env.step(policy(t))
        trace.append(step)
        if step[2] or step[3]:
            break
    return trace


@pytest.mark.parametrize("mode", TELEOP_MODES)
@pytest.mark.parametrize("latency", [0.0, 0.25, 0.5])
def test_a_live_link_is_the_operator_driving_with_a_round_trip_of_latency(mode, latency):
    outages = LinkOutages(mean_gap=math.inf, latency=latency)
    link = TeleopLink(box(), GoToGoal(), mode=mode, outages=outages)
    lam = outages.latency_steps(0.25)
    got = drive_link(link, 400)
    want = drive_directly(box(), GoToGoal(), 400, latency_steps=lam)
    assert len(got) == len(want)
    # the trip reaches the goal, except at a 1 s round trip: 4 turns in flight (0.8 rad) span the turn
    # rule's whole dead band, so it overshoots both ways and zig-zags, still on its way after 100 s
    assert want[-1][-2]["is_success"] == (latency < 0.5)
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g[0], w[0])
        assert g[1:4] == w[1:4]
        np.testing.assert_array_equal(g[4]["pose"], w[4]["pose"])
        assert g[4]["applied_action"] == w[5] and g[4]["controller"] == "operator"
        assert g[4]["link_up"] is True and g[4]["command_age"] == lam * 0.25
    assert [g[4]["time_s"] for g in got] == [0.25 * (t + 1) for t in range(len(got))]


def outage_link(mode: str) -> TeleopLink:
    # link down for steps 20..31 ([5 s, 8 s)), latency 1 step, stale beyond 0.5 s
    outages = LinkOutages(max_outage=3.0, mean_gap=math.inf, latency=0.25, first_at=5.0)
    return TeleopLink(box(), GoToGoal(), mode=mode, outages=outages, stale_after=0.5)


# Hand count: the last command through is issued at step 19 (from the state sent at 18) and lands
# at 20; its age passes 0.5 s at step 22. The link returns at 32: the state sent at 32 reaches the
# operator at 33, whose command lands at 34.
STALE = range(22, 34)
EXPECTED_AGES = [0.25] * 20 + [0.25 * (t - 19) for t in range(20, 34)] + [0.25] * 6


@pytest.mark.parametrize("mode, controller", [("stop", "stop"), ("hold", "hold"), ("shared", "policy")])
def test_an_outage_hands_the_robot_to_its_mode_and_back_to_the_operator(mode, controller):
    env = outage_link(mode)
    policy = [1, 6, 7, 1, 2, 3, 1, 6, 7, 2, 3, 1]                  # the learned policy's choices
    got = drive_link(env, 40, policy=lambda t: policy[t - 22] if t in STALE else 0)
    np.testing.assert_array_equal(np.flatnonzero(~env.link_up[:40]), np.arange(20, 32))
    info = [step[4] for step in got]
    assert [i["link_up"] for i in info] == [not 20 <= t < 32 for t in range(40)]
    assert [i["controller"] for i in info] == ["operator"] * 22 + [controller] * 12 + ["operator"] * 6
    assert [i["command_age"] for i in info] == EXPECTED_AGES
    applied = [i["applied_action"] for i in info]
    if mode == "stop":
        assert applied[22:34] == [None] * 12
        for t in STALE:   # standing still: same pose and observation, reward 0
            np.testing.assert_array_equal(got[t][0], got[t - 1][0])
            np.testing.assert_array_equal(info[t]["pose"], info[t - 1]["pose"])
            assert got[t][1] == 0.0 and info[t]["steps"] == 22
        assert env.unwrapped.steps == 40 - 12
    elif mode == "hold":
        assert applied[20:34] == [applied[20]] * 14                # the command that landed at 20
    else:
        assert applied[22:34] == policy
    # control is back with the operator: the command at 34 answers the state at the start of step 32
    assert applied[34] == GoToGoal()(info[31])
    # the poses are the world fed exactly the applied commands
    reference = box()
    reference.reset(seed=0)
    for step, a in zip(got, applied):
        if a is not None:
            obs, reward, *_ = reference.step(a)
            np.testing.assert_array_equal(obs, step[0])
            assert reward == step[1]
        np.testing.assert_array_equal(reference.pose, step[4]["pose"])


class Veto:
    """A guard that replaces command 6 by 7 and records what it saw."""

    def __init__(self) -> None:
        self.seen = []

    def __call__(self, action, info):
        self.seen.append((action, tuple(info["pose"])))
        return 7 if action == 6 else action


def test_a_guard_sees_every_executed_command_and_may_change_it():
    guard = Veto()
    env = outage_link("shared")
    env.guard = guard
    policy = [1, 6, 7, 1, 2, 3, 1, 6, 7, 2, 3, 1]
    got = drive_link(env, 40, policy=lambda t: policy[t - 22] if t in STALE else 0)
    info = [step[4] for step in got]
    applied = [i["applied_action"] for i in info]
    assert applied[22:34] == [7 if a == 6 else a for a in policy]
    assert [i["guarded"] for i in info] == [t in STALE and policy[t - 22] == 6 for t in range(40)]
    assert len(guard.seen) == 40  # the operator's commands too
    # it judged each command on the robot's pose before the step
    np.testing.assert_array_equal(guard.seen[23][1], info[22]["pose"])
    with pytest.raises(TypeError, match="guard must be callable"):
        TeleopLink(box(), GoToGoal(), guard=3)
    bad = outage_link("shared")
    bad.guard = lambda action, info: 99
    with pytest.raises(ValueError, match="guard"):
        drive_link(bad, 5)


def test_stop_through_a_permanent_outage_truncates_at_the_time_limit():
    outages = LinkOutages(max_outage=1e6, mean_gap=math.inf, latency=0.25, first_at=0.0)
    env = TeleopLink(box(), GoToGoal(), mode="stop", outages=outages, stale_after=0.5, max_steps=30)
    got = drive_link(env, 100, policy=lambda t: None)
    assert len(got) == 30 and got[-1][3] and not got[-1][2]
    assert [s[4]["controller"] for s in got] == ["operator"] * 2 + ["stop"] * 28
    assert env.unwrapped.steps == 2 and got[-1][4]["time_s"] == 7.5


def test_the_schedule_is_reproducible_from_the_seed_and_leaves_the_world_stream_alone():
    outages = LinkOutages(max_outage=15.0, min_outage=1.0, mean_gap=20.0)

    def make():
        world = NavWorld(BOX, actions="s0", max_steps=600)
        return TeleopLink(world, GoToGoal(), mode="shared", outages=outages)

    a, b = make(), make()
    _, info_a = a.reset(seed=3)
    b.reset(seed=3)
    np.testing.assert_array_equal(a.link_up, b.link_up)
    assert (~a.link_up).any() and a.link_up.any() and a.link_up.shape == (600,)
    first = a.link_up.copy()
    a.reset()
    b.reset()
    np.testing.assert_array_equal(a.link_up, b.link_up)            # the stream continues, in step
    assert not np.array_equal(a.link_up, first)
    a.reset(seed=4)
    assert not np.array_equal(a.link_up, b.link_up)
    _, plain = NavWorld(BOX, actions="s0").reset(seed=3)          # the random start is the world's own
    np.testing.assert_array_equal(info_a["pose"], plain["pose"])
    assert info_a["link_up"] == bool(first[0]) and info_a["time_s"] == 0.0


@pytest.mark.parametrize("mode", TELEOP_MODES)
def test_check_env_passes_on_the_teleop_link(mode):
    outages = LinkOutages(max_outage=5.0, mean_gap=5.0)
    world = gym.make("rlnav_edu/Nav-v0", actions="s0")
    check_wrapped(TeleopLink(world, GoToGoal(), mode=mode, outages=outages))


def test_bad_teleop_arguments_are_clear_errors():
    with pytest.raises(ValueError, match="mode='pause'; expected one of 'stop', 'hold', 'shared'"):
        TeleopLink(box(), GoToGoal(), mode="pause")
    with pytest.raises(ValueError, match=r"stale_after must be .* >= the normal command age 0.5 s"):
        TeleopLink(box(), GoToGoal(), outages=LinkOutages(latency=0.5), stale_after=0.25)
    with pytest.raises(ValueError, match="max_steps must be a positive int"):
        TeleopLink(box(), GoToGoal(), max_steps=0)
    with pytest.raises(TypeError, match="outages must be a LinkOutages"):
        TeleopLink(box(), GoToGoal(), outages={"max_outage": 15})
    with pytest.raises(TypeError, match=r"reset\(info\) and __call__\(info\)"):
        TeleopLink(box(), lambda info: 0)
    with pytest.raises(TypeError, match=r"unwrapped.dt > 0"):
        TeleopLink(gym.make("rlnav_edu/CliffWalking-v0"), GoToGoal())
    shared = TeleopLink(box(), GoToGoal(), mode="shared")
    shared.reset(seed=0)
    with pytest.raises(ValueError, match=r"TeleopLink.step \(mode 'shared'\): action None is not in"):
        shared.step(None)

    class Broken(GoToGoal):
        def __call__(self, info):
            return 9

    env = TeleopLink(box(), Broken(), outages=LinkOutages(latency=0.0))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"operator Broken: action 9 is not in Discrete\(8\)"):
        env.step(None)


def test_teleop_link_pickles_mid_outage_and_continues_the_same():
    env = outage_link("shared")
    env.reset(seed=2)
    for _ in range(24):                        # into the stale stretch, messages in flight
        env.step(1)
    clone = pickle.loads(pickle.dumps(env))
    for action in (6, 7, 1, 2, 0, 0, 3, 4, 0, 0, 0, 0):
        a, b = env.step(action), clone.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
        assert {k: a[4][k] for k in ("controller", "applied_action", "command_age")} == \
            {k: b[4][k] for k in ("controller", "applied_action", "command_age")}


# ====================================================================== PreviousAction
def test_previous_action_appends_the_last_command_one_hot():
    from rlnav_edu.worlds.wrappers import PreviousAction

    env = PreviousAction(DelayedAction(gym.make("rlnav_edu/Nav-v0").unwrapped, 2))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (27 + 5,) and env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs[27:], 0.0)  # no action yet
    for action in (3, 1, 1, 4):
        obs, *_ = env.step(action)
        np.testing.assert_array_equal(obs[27:], np.eye(5)[action])  # the command chosen, not applied
    with pytest.raises(TypeError, match="1-D Box"):
        PreviousAction(gym.make("rlnav_edu/CliffWalking-v0"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(PreviousAction(gym.make("rlnav_edu/Nav-v0").unwrapped), skip_render_check=True)


def test_previous_action_can_read_the_applied_command_from_info():
    from rlnav_edu.worlds.wrappers import PreviousAction

    class Applied(gym.Wrapper):  # reports a command other than the one passed, or None
        def step(self, action):
            obs, reward, terminated, truncated, info = self.env.step(action)
            applied = None if action == 0 else 4 - action
            return obs, reward, terminated, truncated, {**info, "applied": applied}

    env = PreviousAction(Applied(gym.make("rlnav_edu/Nav-v0").unwrapped), info_key="applied")
    env.reset(seed=0)
    obs, *_ = env.step(1)
    np.testing.assert_array_equal(obs[27:], np.eye(5)[3])
    obs, *_ = env.step(0)
    np.testing.assert_array_equal(obs[27:], 0.0)
