"""Rollout buffer of shape (T, N, ...) and generalised advantage estimation with time-limit bootstrapping.

``T`` steps per env per rollout, ``N`` envs, ``D`` observation size, ``A`` action size.

Convention (one env, step t): the policy sees ``obs[t]``, takes ``actions[t]`` and gets ``rewards[t]``,
``terminated[t]`` and ``truncated[t]``, which say whether the episode ended with that transition.
With gymnasium's SAME_STEP autoreset ``obs[t + 1]`` is then already the first observation of the next
episode, and the real last observation (``infos["final_obs"]``) is scored separately as
``final_values[t] = V(final_obs)``. The one-step target of step t is

- episode goes on:                    ``rewards[t] + gamma * values[t + 1]`` (``last_values`` at t = T - 1),
- truncated (time limit), not terminated: ``rewards[t] + gamma * final_values[t]``, GAE chain cut,
- terminated (a fall; also when truncated at the same step): ``rewards[t]``, GAE chain cut.
"""

from __future__ import annotations

from typing import Iterator, NamedTuple

import torch


def compute_gae(rewards: torch.Tensor, values: torch.Tensor, last_values: torch.Tensor,
                terminated: torch.Tensor, truncated: torch.Tensor, final_values: torch.Tensor,
                gamma: float, lam: float) -> tuple[torch.Tensor, torch.Tensor]:
    """GAE(gamma, lambda) advantages and value targets under the module's convention.

    Args:
        rewards: (T, N) rewards.
        values: (T, N) ``V(obs[t])`` at collection time.
        last_values: (N,) ``V(obs[T])``, the observation after the last step.
        terminated: (T, N) bool, the episode ended in a terminal state (no bootstrap).
        truncated: (T, N) bool, the episode was cut by a time limit (bootstrap from ``final_values``).
        final_values: (T, N) ``V(final_obs)``; read only where truncated and not terminated.
        gamma: discount factor.
        lam: GAE lambda.

    Returns:
        (advantages (T, N), returns (T, N)) with ``returns = advantages + values``.
    """
    time_out = truncated & ~terminated
    rewards = rewards + gamma * final_values * time_out
    not_done = (~(terminated | truncated)).to(values.dtype)
    next_values = torch.cat([values[1:], last_values.unsqueeze(0)])
    deltas = rewards + gamma * next_values * not_done - values
    advantages = torch.zeros_like(values)
    running = torch.zeros_like(last_values)
    for t in reversed(range(values.shape[0])):
        running = deltas[t] + gamma * lam * not_done[t] * running
        advantages[t] = running
    return advantages, advantages + values


class Batch(NamedTuple):
    """One minibatch of B flattened samples."""

    obs: torch.Tensor
    """(B, D) normalised observations."""
    actions: torch.Tensor
    """(B, A) sampled (unclipped) actions."""
    log_probs: torch.Tensor
    """(B,) log-probabilities under the collecting policy."""
    values: torch.Tensor
    """(B,) values at collection time."""
    advantages: torch.Tensor
    """(B,) GAE advantages."""
    returns: torch.Tensor
    """(B,) value targets."""


class RolloutStorage:
    """Preallocated (T, N, ...) tensors for one rollout; fill with ``insert`` T times, then
    ``compute_returns``, then iterate ``minibatches``; ``clear`` before the next rollout."""

    def __init__(self, num_steps: int, num_envs: int, obs_dim: int, action_dim: int,
                 device: torch.device | str = "cpu") -> None:
        shape = (num_steps, num_envs)
        self.num_steps = num_steps
        self.num_envs = num_envs
        self.obs = torch.zeros(*shape, obs_dim, device=device)
        self.actions = torch.zeros(*shape, action_dim, device=device)
        self.log_probs = torch.zeros(shape, device=device)
        self.values = torch.zeros(shape, device=device)
        self.rewards = torch.zeros(shape, device=device)
        self.terminated = torch.zeros(shape, dtype=torch.bool, device=device)
        self.truncated = torch.zeros(shape, dtype=torch.bool, device=device)
        self.final_values = torch.zeros(shape, device=device)
        self.advantages = torch.zeros(shape, device=device)
        self.returns = torch.zeros(shape, device=device)
        self.step = 0

    def insert(self, obs: torch.Tensor, actions: torch.Tensor, log_probs: torch.Tensor,
               values: torch.Tensor, rewards: torch.Tensor, terminated: torch.Tensor,
               truncated: torch.Tensor, final_values: torch.Tensor) -> None:
        """Store one step of all envs: obs (N, D), actions (N, A), the rest (N,)."""
        if self.step >= self.num_steps:
            raise IndexError(f"rollout storage is full ({self.num_steps} steps); call clear()")
        t = self.step
        self.obs[t] = obs
        self.actions[t] = actions
        self.log_probs[t] = log_probs
        self.values[t] = values
        self.rewards[t] = rewards
        self.terminated[t] = terminated
        self.truncated[t] = truncated
        self.final_values[t] = final_values
        self.step += 1

    def block(self, lo: int, hi: int) -> "RolloutStorage":
        """A storage of envs ``lo .. hi`` whose tensors are views of this one's: what is inserted
        into it lands in these columns here (its own step counter starts at 0)."""
        view = object.__new__(RolloutStorage)
        view.__dict__.update({k: v[:, lo:hi] if isinstance(v, torch.Tensor) else v for k, v in self.__dict__.items()})
        view.num_envs, view.step = hi - lo, 0
        return view

    def clear(self) -> None:
        """Start a new rollout (the tensors are overwritten, not freed)."""
        self.step = 0

    def compute_returns(self, last_values: torch.Tensor, gamma: float, lam: float) -> None:
        """Fill ``advantages`` and ``returns`` (T, N) by ``compute_gae``; ``last_values`` (N,)."""
        self.advantages, self.returns = compute_gae(
            self.rewards, self.values, last_values, self.terminated, self.truncated,
            self.final_values, gamma, lam)

    def minibatches(self, num_minibatches: int, num_epochs: int) -> Iterator[Batch]:
        """Yield ``num_epochs * num_minibatches`` batches of ``T * N // num_minibatches`` samples,
        a fresh random permutation of all T * N samples each epoch."""
        n = self.num_steps * self.num_envs
        size = n // num_minibatches
        flat = [self.obs.flatten(0, 1), self.actions.flatten(0, 1)] + [
            x.flatten() for x in (self.log_probs, self.values, self.advantages, self.returns)]
        for _ in range(num_epochs):
            perm = torch.randperm(n, device=self.obs.device)
            for i in range(num_minibatches):
                idx = perm[i * size:(i + 1) * size]
                yield Batch(*(x[idx] for x in flat))
