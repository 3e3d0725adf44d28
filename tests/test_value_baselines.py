"""CADRL, LSTM-RL and SARL (``hrlnav.baselines.value``): the rotated joint state, the 81
actions, the lookahead against the world, the value targets, the networks, a tiny run
with an exact resume, and their policies."""

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from hrlnav.baselines.value.config import ValueConfig
from hrlnav.baselines.value.joint_state import ACTIONS, Crowd, holonomic_actions, rotated_joint_state
from hrlnav.baselines.value.lookahead import CrowdNavReward, best_actions, lookahead
from hrlnav.baselines.value.nets import CADRL, LSTMRL, NETWORKS, SARL
from hrlnav.baselines.value.policy import ValuePolicy, export, to_local
from hrlnav.baselines.value.trainer import (
    LOG_FIELDS,
    ValueTrainer,
    bootstrapped_targets,
    discounted_returns,
    resume,
    train,
)
from hrlnav.hrl.trainer import WALL_CLOCK_FIELDS
from hrlnav.policies import load_policy_file
from hrlnav.policies.harness import play
from hrlnav.sim.batch import BatchSim

DT = 0.25


def crowd(robot_pos, robot_vel, goal, human_pos, human_vel) -> Crowd:
    t = lambda x: torch.tensor(x, dtype=torch.float64)  # noqa: E731
    radii = torch.full(t(human_pos).shape[:-1], 0.3, dtype=torch.float64)
    return Crowd(t(robot_pos), t(robot_vel), t(goal), t(human_pos), t(human_vel), 1.0, 0.3, radii)


def test_the_joint_state_is_rotated_so_x_points_at_the_goal():
    # Goal straight "north" of the robot: the frame turns by 90 degrees.
    c = crowd([[1.0, 1.0]], [[0.5, 0.0]], [[1.0, 5.0]], [[[3.0, 1.0]]], [[[0.0, -1.0]]])
    row = rotated_joint_state(c)[0, 0].tolist()
    expected = [4.0, 1.0, 0.0, 0.3, 0.0, -0.5] + [0.0, -2.0, -1.0, 0.0, 0.3, 2.0, 0.6]
    assert row == pytest.approx(expected, abs=1e-6)


def test_the_action_set_is_crowdnavs_81_holonomic_velocities():
    a = holonomic_actions(1.0)
    assert a.shape == (ACTIONS, 2) == (81, 2)
    assert a[0].tolist() == [0.0, 0.0]
    speeds = sorted({round(float(s), 12) for s in torch.linalg.vector_norm(a[1:], dim=1)})
    assert speeds == pytest.approx([(math.exp((i + 1) / 5) - 1) / (math.e - 1) for i in range(5)])
    assert max(speeds) == pytest.approx(1.0)
    headings = {round(math.degrees(math.atan2(y, x)) % 360, 9) for x, y in a[1:].tolist()}
    assert sorted(headings) == pytest.approx([22.5 * k for k in range(16)])
    assert len({tuple(r) for r in a.tolist()}) == 81
    assert holonomic_actions(2.0).tolist() == (2 * a).tolist()


def test_crowdnavs_reward_ranks_collision_then_arrival_then_discomfort():
    r = CrowdNavReward()
    gap = torch.tensor([-0.1, -0.1, 0.5, 0.1, 0.5])
    reached = torch.tensor([False, True, True, False, False])
    assert r(gap, reached, DT).tolist() == pytest.approx([-0.25, -0.25, 1.0, (0.1 - 0.2) * 0.5 * DT, 0.0])


def test_the_lookahead_is_one_world_step_with_humans_at_constant_velocity():
    """In squeeze the one human, who cannot see the robot, walks at constant velocity once
    under way; an unguarded robot moves at its action exactly."""
    sim = BatchSim("squeeze", 3, protect=False, stream="val")
    sim.reset()
    actions = holonomic_actions(1.0)
    for _ in range(3):
        sim.step(np.zeros((3, 2), np.float32))
    before = sim.state()
    chosen = np.array([0, 17, 80])
    rewards, after = lookahead(Crowd.of_sim(sim, before), actions, DT, CrowdNavReward())
    sim.step(actions[chosen].numpy().astype(np.float32))
    world = sim.state()
    rows = np.arange(3)
    assert np.allclose(after.robot_pos[rows, chosen].numpy(), world["robot_pos"], atol=1e-6)
    assert np.allclose(after.human_pos[rows, chosen].numpy(), world["human_pos"], atol=1e-9)
    predicted = rotated_joint_state(after)[rows, chosen]
    assert torch.allclose(predicted, rotated_joint_state(Crowd.of_sim(sim, world)), atol=1e-5)
    assert rewards.shape == (3, 81)


def test_value_targets_on_a_hand_made_episode():
    d = 0.9**DT
    rewards = np.array([0.0, -0.01, 1.0], np.float32)
    assert discounted_returns(rewards, d).tolist() == pytest.approx([d * -0.01 + d * d, -0.01 + d, 1.0])
    next_values = np.array([0.5, 0.8, 9.0], np.float32)
    assert bootstrapped_targets(rewards, next_values, d, terminal=True).tolist() == pytest.approx(
        [d * 0.5, -0.01 + d * 0.8, 1.0]
    )
    timed_out = bootstrapped_targets(rewards, next_values, d, terminal=False)
    assert timed_out.tolist() == pytest.approx([d * 0.5, -0.01 + d * 0.8, 1.0 + d * 9.0])


@pytest.mark.parametrize("name", list(NETWORKS))
def test_each_network_gives_one_value_per_state_whatever_the_humans_order(name):
    torch.manual_seed(0)
    net = NETWORKS[name]()
    joint = torch.randn(7, 5, 13)
    joint[..., 11] = torch.rand(7, 5) * 5  # distances (LSTM-RL sorts by them)
    joint[..., :6] = joint[:, :1, :6]  # the robot's part is the same on every row of a state
    values = net(joint)
    assert values.shape == (7,)
    shuffled = joint[:, torch.tensor([3, 0, 4, 1, 2])]
    assert torch.allclose(net(shuffled), values, atol=1e-5)


def test_cadrl_takes_the_lowest_pair_and_sarl_attends_over_humans():
    torch.manual_seed(0)
    joint = torch.randn(4, 3, 13)
    cadrl = CADRL()
    assert torch.allclose(cadrl(joint), torch.stack([cadrl(joint[:, k : k + 1]) for k in range(3)]).amin(0))
    weights = SARL().weights(joint)
    assert weights.shape == (4, 3) and torch.allclose(weights.sum(1), torch.ones(4))


def test_lstm_rl_reads_the_closest_human_last():
    torch.manual_seed(0)
    net = LSTMRL()
    joint = torch.randn(2, 3, 13)
    joint[..., 11] = torch.tensor([[1.0, 3.0, 2.0], [1.0, 3.0, 2.0]])
    seen = {}

    def record(module, inputs, output):
        seen["x"] = inputs[0]

    net.lstm.register_forward_hook(record)
    net(joint)
    assert torch.allclose(seen["x"], net.embed(joint[:, [1, 2, 0]]))


def test_an_env_acts_the_same_whatever_the_batch_it_is_in():
    torch.manual_seed(0)
    policy = ValuePolicy(SARL(), "sarl")
    big = BatchSim("circle", 11, stream="val", protect=False)
    big.reset()
    alone = BatchSim("circle", 1, stream="val", seed=7, protect=False)
    alone.reset()
    assert np.array_equal(policy.world_actions(big)[7], policy.world_actions(alone)[0])


def test_local_actions_become_the_same_world_velocity():
    sim = BatchSim("circle", 4, stream="val", protect=False)
    sim.reset()
    state = sim.state()
    velocity = holonomic_actions(1.0)[[3, 20, 41, 77]].numpy()
    sim.step(to_local(velocity, state["robot_pos"], state["subgoal"]), local=True)
    assert np.allclose(sim.state()["robot_vel"], velocity, atol=1e-6)


def tiny(policy: str, **changes) -> ValueConfig:
    settings = {
        "run.policy": policy,
        "value.demo_episodes": 6,
        "value.il_epochs": 2,
        "value.updates_per_episode": 3.0,
        "value.target_every": 2,
        "value.epsilon_episodes": 4,
        "run.num_envs": 3,
        "run.steps": 600,
        "run.val_every": 300,
        "run.val_episodes": 3,
        "run.checkpoint_every": 300,
        "world.scene": "squeeze",
        **changes,
    }
    return ValueConfig().updated(settings, "test")


@pytest.mark.parametrize("name", list(NETWORKS))
def test_a_tiny_run_writes_its_folder_and_its_policy_plays(tmp_path, name):
    out = tmp_path / name
    trainer = train(tiny(name), out)
    assert {p.name for p in out.iterdir()} >= {"config.toml", "progress.csv", "checkpoint.pt", "best.pt"}
    assert trainer.env_steps >= 600 and trainer.episodes > 0
    header = (out / "progress.csv").read_text().splitlines()[0]
    assert header == ",".join(LOG_FIELDS)
    policy = load_policy_file(out / "best.pt")
    assert isinstance(policy, ValuePolicy) and policy.name == name and not policy.guard.protect
    assert len(play(policy, "squeeze", episodes=2, stream="test")) == 2
    exported = export(out / "best.pt", tmp_path / f"{name}.pt")
    assert exported["config"]["run"]["policy"] == name
    assert load_policy_file(tmp_path / f"{name}.pt").name == name


def test_cadrl_trains_with_one_human_and_the_others_with_the_scenes(tmp_path):
    assert ValueTrainer(tiny("cadrl", **{"world.scene": "circle"}), tmp_path / "c").sim.num_humans == 1
    assert ValueTrainer(tiny("sarl", **{"world.scene": "circle"}), tmp_path / "s").sim.num_humans == 5


def test_a_resumed_run_ends_as_the_uninterrupted_one(tmp_path):
    whole = train(tiny("sarl"), tmp_path / "whole")
    cut = ValueTrainer(tiny("sarl"), tmp_path / "cut")
    cut.run(until=320)  # stops after the checkpoint at 300 steps, as a kill would
    resumed = resume(tmp_path / "cut")
    for a, b in zip(whole.net.state_dict().values(), resumed.net.state_dict().values()):
        assert torch.equal(a, b)

    def rows(path: Path) -> list[list[str]]:
        lines = [line.split(",") for line in path.read_text().splitlines()]
        keep = [i for i, name in enumerate(lines[0]) if name not in WALL_CLOCK_FIELDS]
        return [[line[i] for i in keep] for line in lines]

    assert rows(tmp_path / "whole" / "progress.csv") == rows(tmp_path / "cut" / "progress.csv")


@pytest.mark.parametrize(
    "change, message",
    [
        ({"value.gamma": 1.5}, "value.gamma"),
        ({"run.policy": "dqn"}, "run.policy"),
        ({"value.epsilon_start": -0.1}, "value.epsilon_start"),
        ({"value.train_humans": 0}, "value.train_humans"),
    ],
)
def test_bad_settings_name_the_field(change, message):
    with pytest.raises(ValueError, match=message.replace(".", r"\.")):
        ValueConfig().updated(change, "test")


def test_a_file_of_another_kind_is_refused(tmp_path):
    shipped = Path(__file__).resolve().parents[1] / "python" / "hrlnav" / "policies" / "circle-hrl.pt"
    with pytest.raises(ValueError, match="circle-hrl.pt"):
        ValuePolicy.load(shipped)


def test_the_policy_heads_for_the_goal_when_its_value_is_the_goal_distance():
    class TowardGoal(torch.nn.Module):
        def forward(self, joint):
            return -joint[:, 0, 0]

    sim = BatchSim("squeeze", 2, protect=False, humans=1, stream="val")
    sim.reset()
    state = sim.state()
    crowd_now = Crowd.of_sim(sim, state)
    best = best_actions(TowardGoal(), crowd_now, holonomic_actions(1.0), DT, 0.9, CrowdNavReward())
    chosen = holonomic_actions(1.0)[best].numpy()
    to_goal = state["robot_goal"] - state["robot_pos"]
    cos = (chosen * to_goal).sum(1) / np.linalg.norm(chosen, axis=1) / np.linalg.norm(to_goal, axis=1)
    assert (cos > math.cos(math.radians(11.25))).all() and np.allclose(np.linalg.norm(chosen, axis=1), 1.0)


def test_the_joint_state_and_the_lookahead_use_each_humans_own_radius():
    sim = BatchSim("circle", 2, human_radius_max=0.5, seed=3)
    sim.reset()
    state = sim.state()
    radii = torch.from_numpy(state["human_radius"])
    assert len(set(state["human_radius"].ravel().tolist())) > 1, "the radii differ between humans"
    crowd = Crowd.of_sim(sim, state)
    joint = rotated_joint_state(crowd)
    assert torch.allclose(joint[..., 6 + 4].double(), radii, atol=1e-6), "the human's radius column"
    assert torch.allclose(joint[..., 6 + 6].double(), radii + 0.3, atol=1e-6), "radius plus the robot's"
    actions = holonomic_actions(1.0)
    _, after = lookahead(crowd, actions, DT, CrowdNavReward())
    assert torch.equal(after.human_radius, radii[:, None].expand(-1, len(actions), -1))
