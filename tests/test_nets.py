"""The network pieces: the patch convolution is a 1-D convolution, actors start straight
at their target, critics split into features and value without changing the answer, and
the encoder's cells are a named setting that must tile the laser."""

import pytest
import torch

from hrlnav.hrl.config import ENCODERS
from hrlnav.hrl.nets import Actor, Critic, LaserEncoder, PatchConv1d, subgoal_actor


def test_a_patch_convolution_is_a_conv1d_whose_kernel_equals_its_stride():
    torch.manual_seed(0)
    conv = torch.nn.Conv1d(9, 32, kernel_size=4, stride=4)
    patch = PatchConv1d(9, 32, 4)
    with torch.no_grad():
        # Conv1d weights are (filters, channels, width); a patch lists width-major.
        patch.linear.weight.copy_(conv.weight.permute(0, 2, 1).reshape(32, 36))
        patch.linear.bias.copy_(conv.bias)
    x = torch.rand(5, 9, 360)
    torch.testing.assert_close(patch(x.transpose(1, 2)), conv(x).transpose(1, 2), atol=1e-5, rtol=1e-5)


def observation(goal_distance: float, batch: int = 3) -> tuple[torch.Tensor, torch.Tensor]:
    laser = torch.rand(batch, 9, 360) * 6
    vector = torch.tensor([[0.0, goal_distance, 0.3, 0.5, goal_distance]]).repeat(batch, 1)
    return laser, vector


def test_an_untrained_low_actor_heads_straight_for_its_target_at_full_speed():
    torch.manual_seed(1)
    action = Actor(6.0, 1.0)(*observation(3.0))
    torch.testing.assert_close(action, torch.tensor([[0.0, 1.0]]).repeat(3, 1), atol=0.03, rtol=0)


def test_an_untrained_high_actor_picks_the_goal_itself_or_5_m_toward_it():
    torch.manual_seed(2)
    high = subgoal_actor(6.0, 5.0)
    torch.testing.assert_close(high(*observation(2.0)), torch.tensor([[0.0, 2.0]]).repeat(3, 1), atol=0.1, rtol=0)
    torch.testing.assert_close(high(*observation(9.0)), torch.tensor([[0.0, 5.0]]).repeat(3, 1), atol=0.2, rtol=0)


def test_actors_can_reach_every_point_of_their_disc_including_backwards():
    actor = Actor(6.0, 1.0)
    with torch.no_grad():
        actor.head[2].bias.copy_(torch.tensor([0.0, -5.0]))  # tanh -> -1: (0, 1) + 2 * (0, -1) = (0, -1)
    action = actor(*observation(3.0))
    assert torch.all(action[:, 1] < -0.9) and torch.all(action.norm(dim=1) <= 1.0 + 1e-6)


def test_critic_value_of_its_features_is_its_forward_pass():
    critic = Critic(6.0, 1.0)
    laser, vector = observation(4.0)
    action = torch.rand(3, 2)
    torch.testing.assert_close(critic.value(critic.features(laser), vector, action), critic(laser, vector, action))


def test_encoders_by_name_tile_the_laser_and_wider_cells_shrink_the_last_layer():
    shapes = {name: Actor(6.0, 1.0, kernels=kernels).encoder.out.in_features for name, kernels in ENCODERS.items()}
    assert shapes == {"8-degree": 32 * 45, "24-degree": 32 * 15}
    action = Actor(6.0, 1.0, kernels=ENCODERS["24-degree"])(*observation(3.0))
    assert action.shape == (3, 2)
    with pytest.raises(ValueError, match="tile the 360 beams"):
        LaserEncoder(kernels=(7, 2))


def test_a_batch_stored_beam_by_beam_gives_the_same_bits_as_one_stored_as_observed():
    torch.manual_seed(3)
    actor, critic = Actor(6.0, 1.0), Critic(6.0, 1.0)
    laser, vector = observation(3.0, batch=8)
    beam_major = laser.transpose(1, 2).contiguous().transpose(1, 2)  # the replay's layout
    assert torch.equal(actor(laser, vector), actor(beam_major, vector))
    assert torch.equal(critic.features(laser), critic.features(beam_major))
