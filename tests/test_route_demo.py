"""Scripted routes round the scene's centre (``hrlnav.baselines.route``) and ``hrlnav clone-route``,
which copies one into a hierarchy's high actor."""

import csv
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import torch

from hrlnav.baselines.route import BearingRoute, PredictedSide, Route, RouteConfig, _fit, clone_route
from hrlnav.hrl import checkpoint
from hrlnav.hrl.nets import Actor, subgoal_actor
from hrlnav.policies import SHIPPED, LearnedPolicy, SubgoalRule
from hrlnav.sim import Guard
from test_training import tiny

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_the_route_heads_for_a_point_left_of_the_midpoint_then_for_the_goal():
    route = Route(3, via=6.0, subgoal_radius=5.0)
    goal = np.tile([0.0, 16.0], (3, 1))
    start = {"robot_pos": np.zeros((3, 2)), "robot_goal": goal, "steps": np.zeros(3)}
    first = route.offsets(start, np.full(3, 16.0), np.array([True, True, False]))
    np.testing.assert_allclose(route.points[:2], [[-6.0, 8.0]] * 2)  # left (-x) of (0, 8)
    np.testing.assert_allclose(first[0], [-3.0, 4.0], atol=1e-6)  # 5 m toward it
    np.testing.assert_array_equal(first[2], [0.0, 0.0], err_msg="a world not asked gets nothing")

    # Mid-episode: near the via point, or as near the goal as it, the route turns to the goal.
    later = {**start, "robot_pos": np.array([[-5.0, 7.5], [-0.5, 12.0], [0.0, 0.0]]), "steps": np.full(3, 40)}
    distance = np.linalg.norm(goal - later["robot_pos"], axis=1)
    turned = route.offsets(later, distance, np.array([True, True, False]))
    np.testing.assert_allclose(turned[:2, 0], 0.0)
    np.testing.assert_allclose(turned[:2, 1], [5.0, distance[1]], rtol=1e-6)
    assert not np.isfinite(route.points[:2, 0]).any()


def test_a_robot_far_across_its_start_goal_line_goes_round_its_own_side():
    # Left of (0, 8) is -x. Three robots: 3 m on the via point's side, 0.5 m across the
    # line and 1.5 m across; with switch 1 m only the last goes round the right, via (6, 8).
    def at(switch):
        route = Route(3, via=6.0, subgoal_radius=5.0, switch=switch)
        goal = np.tile([0.0, 16.0], (3, 1))
        start = {"robot_pos": np.zeros((3, 2)), "robot_goal": goal, "steps": np.zeros(3)}
        route.offsets(start, np.full(3, 16.0), np.ones(3, bool))
        later = {**start, "robot_pos": np.array([[-3.0, 4.0], [0.5, 4.0], [1.5, 4.0]]), "steps": np.full(3, 20)}
        offsets = route.offsets(later, np.linalg.norm(goal - later["robot_pos"], axis=1), np.ones(3, bool))
        return route.points, offsets

    points, offsets = at(switch=1.0)
    np.testing.assert_allclose(points, [[-6.0, 8.0], [-6.0, 8.0], [6.0, 8.0]])
    assert offsets[2, 0] > 2 and offsets[1, 0] < -2, "goal frame: +x is the robot's right"
    points, _ = at(switch=float("inf"))
    np.testing.assert_allclose(points, [[-6.0, 8.0]] * 3, err_msg="inf: the side chosen at the start holds")


def test_a_bearing_route_leans_off_the_goal_by_its_bearing_less_as_the_goal_nears():
    # Left is -x in the goal frame. At 16 m the whole 50 degrees, at 11 m half, within 6 m none.
    route = BearingRoute(4, bearing=np.radians(50.0), via=6.0, subgoal_radius=5.0)
    goal = np.tile([0.0, 16.0], (4, 1))
    start = {"robot_pos": np.zeros((4, 2)), "robot_goal": goal, "steps": np.zeros(4)}
    first = route.offsets(start, np.full(4, 16.0), np.array([True, True, True, False]))
    np.testing.assert_allclose(first[0], 5 * np.array([-np.sin(np.radians(50)), np.cos(np.radians(50))]), rtol=1e-6)
    np.testing.assert_array_equal(first[3], [0.0, 0.0], err_msg="a world not asked gets nothing")

    # Three robots at 11 m, 11 m and 4 m from the goal, the first two far apart.
    later = {
        **start,
        "robot_pos": np.array([[-3.0, 5.4], [-1.0, 5.05], [0.0, 12.0], [0.0, 0.0]]),
        "steps": np.full(4, 40),
    }
    distance = np.array([11.0, 11.0, 4.0, 16.0])
    turned = route.offsets(later, distance, np.ones(4, bool))
    np.testing.assert_allclose(turned[0], 5 * np.array([-np.sin(np.radians(25)), np.cos(np.radians(25))]), rtol=1e-6)
    np.testing.assert_array_equal(turned[1], turned[0], err_msg="only the goal distance and the side matter")
    np.testing.assert_allclose(turned[2], [0.0, 4.0], err_msg="near the goal, straight at it")


def test_a_bearing_route_robot_far_across_its_start_goal_line_goes_round_its_own_side():
    def sides(switch):
        route = BearingRoute(3, bearing=np.radians(50.0), via=6.0, subgoal_radius=5.0, switch=switch)
        goal = np.tile([0.0, 16.0], (3, 1))
        start = {"robot_pos": np.zeros((3, 2)), "robot_goal": goal, "steps": np.zeros(3)}
        route.offsets(start, np.full(3, 16.0), np.ones(3, bool))
        later = {**start, "robot_pos": np.array([[-3.0, 4.0], [0.5, 4.0], [1.5, 4.0]]), "steps": np.full(3, 20)}
        return np.sign(route.offsets(later, np.full(3, 12.0), np.ones(3, bool))[:, 0])

    np.testing.assert_array_equal(sides(switch=1.0), [-1, -1, 1], err_msg="only 1.5 m across goes round the right")
    np.testing.assert_array_equal(sides(switch=float("inf")), [-1, -1, -1])


SIGHT = PredictedSide(reach=6.3, contact=0.6, robot_speed=1.0, human_speed=1.0)


def test_the_predicted_side_avoids_a_human_whose_walk_through_the_centre_crosses_the_route():
    # The robot crosses from (0, -8) to (0, 8); the left route heads for (-6, 0). A human
    # 2 m to its left on the circle walks toward (2, 8), across the left route's first
    # metres; one 2 m to its right walks across the right route's.
    pos, goal = np.tile([0.0, -8.0], (3, 1)), np.tile([0.0, 8.0], (3, 1))
    humans = np.array([[[-2.0, -8.0]], [[2.0, -8.0]], [[-7.0, 1.0]]])  # the last is out of view
    np.testing.assert_array_equal(SIGHT.signs(pos, goal, humans, via=6.0), [-1.0, 1.0, 1.0])
    nobody = np.full((1, 1, 2), 50.0)
    assert SIGHT.signs(pos[:1], goal[:1], nobody, via=6.0)[0] == 1.0, "with nobody in view: left"


def test_a_route_with_a_chooser_heads_for_the_side_it_picks():
    route = Route(2, via=6.0, subgoal_radius=5.0, chooser=SIGHT)
    start = {
        "robot_pos": np.tile([0.0, -8.0], (2, 1)),
        "robot_goal": np.tile([0.0, 8.0], (2, 1)),
        "steps": np.zeros(2),
        "human_pos": np.array([[[-2.0, -8.0]], [[2.0, -8.0]]]),
    }
    first = route.offsets(start, np.full(2, 16.0), np.ones(2, bool))
    np.testing.assert_allclose(route.points, [[6.0, 0.0], [-6.0, 0.0]])
    assert first[0, 0] > 2 and first[1, 0] < -2, "goal frame: +x is the robot's right"


def test_a_bearing_route_with_a_chooser_leans_to_the_side_it_picks():
    route = BearingRoute(2, bearing=np.radians(50.0), via=6.0, subgoal_radius=5.0, chooser=SIGHT)
    start = {
        "robot_pos": np.tile([0.0, -8.0], (2, 1)),
        "robot_goal": np.tile([0.0, 8.0], (2, 1)),
        "steps": np.zeros(2),
        "human_pos": np.array([[[-2.0, -8.0]], [[2.0, -8.0]]]),
    }
    first = route.offsets(start, np.full(2, 16.0), np.ones(2, bool))
    assert first[0, 0] > 3 and first[1, 0] < -3, "the first round the right, the second round the left"


def test_labelled_starts_join_the_imitation_data():
    def labels(starts):
        torch.manual_seed(0)
        rounds = clone_route(
            subgoal_actor(6.0, 5.0),
            Actor(6.0, 1.0),
            Guard(),
            SubgoalRule(),
            scene="concentric",
            sim_kwargs={},
            via=6.0,
            rounds=1,
            episodes=3,
            seed=0,
            side="predicted",
            starts=starts,
        )
        return rounds[0].labels

    assert labels(7) == labels(0) + 7
    for bad, message in (({"side": "right"}, "side must be one of"), ({"loss": "huber"}, "loss must be one of")):
        with pytest.raises(ValueError, match=message):
            clone_route(
                subgoal_actor(6.0, 5.0),
                Actor(6.0, 1.0),
                Guard(),
                SubgoalRule(),
                scene="concentric",
                sim_kwargs={},
                via=6.0,
                rounds=1,
                episodes=3,
                seed=0,
                **bad,
            )


def test_more_epochs_fit_the_labels_closer():
    def fit(epochs):
        torch.manual_seed(0)
        rounds = clone_route(
            subgoal_actor(6.0, 5.0),
            Actor(6.0, 1.0),
            Guard(),
            SubgoalRule(),
            scene="concentric",
            sim_kwargs={},
            via=6.0,
            rounds=1,
            episodes=3,
            seed=0,
            epochs=epochs,
        )
        return rounds[0].fit_loss

    # A few dozen labels make one batch, so 8 epochs are MIN_UPDATES' 200 updates.
    eight = fit(8)
    assert fit(1) == eight
    assert fit(800) < eight


def test_the_absolute_loss_picks_a_side_where_the_squared_loss_goes_between():
    # One observation, labelled round the right 3 times in 5 and round the left twice.
    laser, vector = np.full((500, 9, 360), 6.0, np.float32), np.tile(np.float32([0, 16, 0, 0, 16]), (500, 1))
    labels = np.tile(np.float32([-3.0, 4.0]), (500, 1))
    labels[:300, 0] = 3.0

    def fitted(loss):
        torch.manual_seed(0)
        high = subgoal_actor(6.0, 5.0)
        fit = _fit(high, torch.optim.Adam(high.parameters(), lr=3e-4), laser, vector, labels, 1, loss)
        with torch.no_grad():
            return high(torch.as_tensor(laser[:1]), torch.as_tensor(vector[:1]))[0].numpy(), fit

    (mean_x, _), squared_fit = fitted("squared")
    (median_x, _), absolute_fit = fitted("absolute")
    assert abs(mean_x - 0.6) < 0.3, f"the mean of the labels ({mean_x})"
    assert abs(median_x - 3.0) < 0.3, f"the median: round the right ({median_x})"
    assert absolute_fit > squared_fit, "the fit reported is the squared error, whichever the loss"


@pytest.mark.parametrize("bearing", [0.0, 50.0], ids=["via point", "bearing"])
def test_cloning_teaches_a_fresh_high_actor_the_route_and_is_repeatable(bearing):
    def clone():
        torch.manual_seed(0)
        high, low = subgoal_actor(6.0, 5.0), Actor(6.0, 1.0)
        rounds = clone_route(
            high,
            low,
            Guard(),
            SubgoalRule(),
            scene="concentric",
            sim_kwargs={},
            via=6.0,
            rounds=2,
            episodes=6,
            seed=0,
            bearing=bearing,
        )
        return high, rounds

    high, rounds = clone()
    assert [(r.number, r.driver, r.episodes) for r in rounds] == [(0, "route", 6), (1, "clone", 6)]
    assert rounds[1].labels > rounds[0].labels > 6, "every option start of every round is labelled"
    assert rounds[1].fit_loss < 1.0, "m^2: the copy is within a metre of the route's sub-goals"
    assert all(abs(r.success + r.collision + r.timeout - 1) < 1e-9 for r in rounds)
    laser, vector = torch.full((1, 9, 360), 6.0), torch.tensor([[0.0, 16.0, 0.0, 0.0, 16.0]])
    with torch.no_grad():
        first = high(laser, vector)[0]  # the start of a crossing with nobody in sight
    assert first[0] < -1.5, f"it leans left, as the route does ({first.tolist()})"
    again, _ = clone()
    for a, b in zip(high.parameters(), again.parameters()):
        assert torch.equal(a, b)


def test_clone_route_writes_a_run_folder_whose_policy_evaluates_as_route(tmp_path):
    """End to end on a tiny budget: the recipe, with one round of 4 episodes, 8 labelled
    starts and a 4-episode validation, from the shipped concentric hierarchy."""
    run = tmp_path / "route"
    cli = lambda *argv: subprocess.run(
        [sys.executable, "-m", "hrlnav.cli", *argv],
        capture_output=True,  # noqa: E731
        text=True,
        cwd=ROOT,
    )
    out = cli(
        "clone-route",
        "--config",
        "configs/concentric-route.toml",
        "--out",
        str(run),
        "--rounds",
        "1",
        "--episodes",
        "4",
        "--starts",
        "8",
        "--val-episodes",
        "4",
    )
    assert out.returncode == 0, out.stderr
    assert sorted(p.name for p in run.iterdir()) == ["best.pt", "config.toml", "demo.csv", "provenance.json"]
    rows = list(csv.DictReader((run / "demo.csv").open()))
    assert [row["driver"] for row in rows] == ["route"] and rows[0]["val_success"] != ""
    config = RouteConfig.from_toml(run / "config.toml")
    assert (config.route.rounds, config.route.episodes, config.route.via) == (1, 4, 6.0)
    best = checkpoint.load(run / "best.pt")
    assert best["val_success"] == float(rows[0]["val_success"]) and best["env_steps"] == 0
    assert RouteConfig.of_saved(best["route"], "best.pt") == config
    policy = LearnedPolicy.load(run / "best.pt")
    start = LearnedPolicy.load(SHIPPED / "concentric-hrl.pt")
    assert policy.name == "hrl" and policy.rule == SubgoalRule(False, 6.0) and policy.guard == Guard()
    for a, b in zip(policy.low.parameters(), start.low.parameters()):
        assert torch.equal(a, b), "the low actor is the start's"
    assert not all(torch.equal(a, b) for a, b in zip(policy.high.parameters(), start.high.parameters()))
    evaluated = cli(
        "eval", "--policy", "route", "--checkpoint", str(run / "best.pt"), "--scene", "concentric", "--episodes", "2"
    )
    assert evaluated.returncode == 0 and "success rate" in evaluated.stdout, evaluated.stderr
    again = cli("clone-route", "--out", str(run), "--rounds", "1", "--episodes", "4", "--starts", "0")
    assert again.returncode != 0 and "already holds a run" in again.stderr


def test_the_route_config_names_its_mistakes_and_the_trainer_knows_no_routes():
    for changes, message in (
        ({"side": "right"}, "route.side must be left or predicted, got 'right'"),
        ({"switch": float("nan")}, r"route.switch must be >= 0 .inf: never., got nan"),
        ({"bearing": 90.0}, r"route.bearing must be in \[0, 90\) degrees, got 90"),
        ({"loss": "huber"}, "route.loss must be squared or absolute, got 'huber'"),
        ({"epochs": 0}, "route.epochs must be >= 1, got 0"),
        ({"starts": -1}, "route.starts must be >= 0"),
        ({"via": 0.0}, "route.via must be finite and > 0"),
        ({"rounds": 1, "episodes": 1, "starts": 100_000}, "must be <= 100,000 .* got 100,001"),
    ):
        with pytest.raises(ValueError, match=message):
            RouteConfig().updated(changes, "test")
    with pytest.raises(ValueError, match="unknown setting 'high_demo_via'"):
        tiny(high_demo_via=6.0)
