"""CrowdNav's three value networks over rotated joint states (M, N, 13) -> values (M,)
(SPEC 7). The layer sizes are CrowdNav's defaults.

Each takes an optional ``present`` (M, N) bool: rows of humans not in the world are left
out (at least one must be present per row). Without it every row counts, on the same
code path the shipped files were trained on."""

from __future__ import annotations

import torch
from torch import nn

from hrlnav.baselines.value.joint_state import DISTANCE, JOINT_FEATURES, ROBOT_FEATURES


def mlp(sizes: list[int], last_relu: bool = False) -> nn.Sequential:
    """Linear layers of ``sizes`` with ReLUs between (and after the last with ``last_relu``)."""
    layers: list[nn.Module] = []
    for k, (a, b) in enumerate(zip(sizes, sizes[1:])):
        layers.append(nn.Linear(a, b))
        if k < len(sizes) - 2 or last_relu:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class CADRL(nn.Module):
    """Chen et al.'s pairwise value: an MLP 150-100-100-1 on each (robot, human) row; the
    crowd's value is the lowest pair's (the nearest danger decides)."""

    def __init__(self) -> None:
        super().__init__()
        self.value = mlp([JOINT_FEATURES, 150, 100, 100, 1])

    def forward(self, joint: torch.Tensor, present: torch.Tensor | None = None) -> torch.Tensor:
        pairs = self.value(joint)[..., 0]
        return (pairs if present is None else pairs.masked_fill(~present, torch.inf)).amin(dim=1)


class LSTMRL(nn.Module):
    """Everett et al.'s LSTM over the humans sorted by distance, farthest first (the
    closest weighs most in the last hidden state), each embedded by an MLP 150-100-100-50;
    the last hidden state (50) joined with the robot's features into an MLP 150-100-100-1."""

    def __init__(self) -> None:
        super().__init__()
        self.embed = mlp([JOINT_FEATURES, 150, 100, 100, 50])
        self.lstm = nn.LSTM(50, 50, batch_first=True)
        self.value = mlp([ROBOT_FEATURES + 50, 150, 100, 100, 1])

    def forward(self, joint: torch.Tensor, present: torch.Tensor | None = None) -> torch.Tensor:
        distance = joint[..., DISTANCE]
        if present is not None:
            # Absent humans sort last and are cut off the sequence.
            distance = distance.masked_fill(~present, -torch.inf)
        order = distance.argsort(dim=1, descending=True, stable=True)
        joint = joint.gather(1, order[..., None].expand_as(joint))
        embedded = self.embed(joint)
        if present is None:
            _, (hidden, _) = self.lstm(embedded)
        else:
            lengths = present.sum(dim=1).cpu()
            packed = nn.utils.rnn.pack_padded_sequence(embedded, lengths, batch_first=True, enforce_sorted=False)
            _, (hidden, _) = self.lstm(packed)
        return self.value(torch.cat([joint[:, 0, :ROBOT_FEATURES], hidden[0]], dim=1))[:, 0]


class SARL(nn.Module):
    """Chen et al.'s socially attentive value: each row embedded (MLP 150-100, e_i) and
    featured (MLP 100-50, h_i); attention scores from an MLP 100-100-1 on [e_i, mean_j
    e_j], softmax over humans; the weighted sum of h_i joined with the robot's features
    into an MLP 150-100-100-1."""

    def __init__(self) -> None:
        super().__init__()
        self.embed = mlp([JOINT_FEATURES, 150, 100], last_relu=True)
        self.feature = mlp([100, 100, 50])
        self.attention = mlp([200, 100, 100, 1])
        self.value = mlp([ROBOT_FEATURES + 50, 150, 100, 100, 1])

    def weights(self, joint: torch.Tensor, present: torch.Tensor | None = None) -> torch.Tensor:
        """The attention weights over humans (M, N); 0 for an absent one."""
        return self._weights(self.embed(joint), present)

    def _weights(self, e: torch.Tensor, present: torch.Tensor | None) -> torch.Tensor:
        if present is None:
            crowd = e.mean(dim=1, keepdim=True).expand_as(e)
            return torch.softmax(self.attention(torch.cat([e, crowd], dim=-1))[..., 0], dim=1)
        here = present[..., None].to(e.dtype)
        crowd = ((e * here).sum(dim=1, keepdim=True) / here.sum(dim=1, keepdim=True)).expand_as(e)
        scores = self.attention(torch.cat([e, crowd], dim=-1))[..., 0].masked_fill(~present, -torch.inf)
        return torch.softmax(scores, dim=1)

    def forward(self, joint: torch.Tensor, present: torch.Tensor | None = None) -> torch.Tensor:
        e = self.embed(joint)
        weighted = (self._weights(e, present)[..., None] * self.feature(e)).sum(dim=1)
        return self.value(torch.cat([joint[:, 0, :ROBOT_FEATURES], weighted], dim=1))[:, 0]


#: The value-based baselines by name.
NETWORKS: dict[str, type[nn.Module]] = {"cadrl": CADRL, "lstm-rl": LSTMRL, "sarl": SARL}
