"""The paper's differentiable logic network: one conjunction layer, one disjunction layer.

Each neuron holds a membership weight per input, squashed to (0, 1). A conjunction
neuron computes ``Π_i F_c(x_i, m_i)`` with ``F_c(x, m) = 1 - m(1 - x)``, so an input
with membership 0 is ignored and one with membership 1 must be true; a disjunction
neuron computes ``1 - Π_j (1 - F_d(c_j, m_j))`` with ``F_d(x, m) = x m``. Products of
many factors vanish, so both go through the logic activation
``P(v) = -1 / (-1 + log v)``, which maps 1 to 1 and 0 to 0 but decays slowly between.
After training, memberships above one half are read out as a crisp DNF.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch import nn

from learners.config import LNNConfig

_EPS = 1e-6


def logic_activation(log_v: torch.Tensor) -> torch.Tensor:
    """``P(v) = -1/(-1 + log v)``, taking ``log v`` so products never underflow."""
    return -1.0 / (-1.0 + log_v)


class LogicNetwork(nn.Module):
    """DNF over literal inputs ``[x, 1-x]``: conjunctions of literals, then their OR."""

    def __init__(self, n_features: int, n_conjunctions: int, init_scale: float = 0.5) -> None:
        super().__init__()
        self.n_features = n_features
        self.conj = nn.Parameter(torch.randn(n_conjunctions, 2 * n_features) * init_scale - 2.0)
        self.disj = nn.Parameter(torch.randn(n_conjunctions) * init_scale + 1.0)

    def memberships(self) -> tuple[torch.Tensor, torch.Tensor]:
        return torch.sigmoid(self.conj), torch.sigmoid(self.disj)

    def conjunctions(self, x: torch.Tensor) -> torch.Tensor:
        literals = torch.cat([x, 1.0 - x], dim=-1)  # (batch, 2F)
        m_c, _ = self.memberships()
        factors = 1.0 - m_c.unsqueeze(0) * (1.0 - literals.unsqueeze(1))  # (batch, K, 2F)
        return logic_activation(torch.log(factors.clamp_min(_EPS)).sum(-1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        c = self.conjunctions(x)
        _, m_d = self.memberships()
        factors = 1.0 - c * m_d.unsqueeze(0)
        return 1.0 - logic_activation(torch.log(factors.clamp_min(_EPS)).sum(-1))


def train_network(
    features: np.ndarray,
    labels: np.ndarray,
    weights: np.ndarray,
    config: LNNConfig,
    *,
    seed: int = 0,
    done: Callable[[LogicNetwork], bool] | None = None,
) -> LogicNetwork:
    """Adam on weighted cross-entropy plus an L2 penalty on the memberships.

    The penalty pulls memberships to 0, so a literal stays in a rule only while the
    data needs it there: rules come out short. ``done`` is asked every few epochs
    whether the crisp readout is already good enough to stop. ``config.restarts`` is
    the caller's business: this trains one network, from ``seed``.
    """
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # these networks are tiny: threads only add overhead
    try:
        return _train(features, labels, weights, config, seed, done)
    finally:
        torch.set_num_threads(threads)


def _train(
    features: np.ndarray,
    labels: np.ndarray,
    weights: np.ndarray,
    config: LNNConfig,
    seed: int,
    done: Callable[[LogicNetwork], bool] | None,
) -> LogicNetwork:
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    x = torch.as_tensor(features, dtype=torch.float32)
    y = torch.as_tensor(labels, dtype=torch.float32)
    w = torch.as_tensor(weights, dtype=torch.float32)
    net = LogicNetwork(x.shape[1], config.conjunctions)
    opt = torch.optim.Adam(net.parameters(), lr=config.learning_rate)
    n = x.shape[0]
    for epoch in range(config.epochs):
        if done is not None and epoch >= config.min_epochs and epoch % 5 == 0 and done(net):
            break
        order = torch.randperm(n, generator=gen)
        for start in range(0, n, config.batch_size):
            idx = order[start : start + config.batch_size]
            pred = net(x[idx]).clamp(_EPS, 1 - _EPS)
            bce = -(y[idx] * torch.log(pred) + (1 - y[idx]) * torch.log(1 - pred))
            loss = (bce * w[idx]).sum() / w[idx].sum()
            m_c, m_d = net.memberships()
            loss = loss + config.l2 * (m_c.pow(2).sum() + m_d.pow(2).sum())
            opt.zero_grad()
            loss.backward()
            opt.step()
    return net


def crisp_dnf(net: LogicNetwork) -> list[list[int]]:
    """Read the trained network out as conjunctions of literal indices.

    Index ``i < F`` is feature ``i`` true; ``i >= F`` is feature ``i - F`` false.
    """
    m_c, m_d = net.memberships()
    conj = (m_c > 0.5).detach().numpy()
    active = (m_d > 0.5).detach().numpy()
    return [list(np.flatnonzero(conj[k])) for k in range(conj.shape[0]) if active[k]]
