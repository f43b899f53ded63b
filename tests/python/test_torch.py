"""The module in an ordinary PyTorch agent: a few iterations of REINFORCE with a
linear Gaussian policy on a VecEnv, with Debian's python3-torch."""
import numpy as np
import pytest

import aerograd

torch = pytest.importorskip("torch")


def mean_return(env, policy, steps):
    """Undiscounted return per copy of the policy's mean action over `steps` steps."""
    obs, _ = env.reset(seed=1000)
    total = np.zeros(env.num_envs)
    for _ in range(steps):
        with torch.no_grad():
            u = policy(torch.from_numpy(obs.copy())).numpy()
        obs, rewards, _, _, _ = env.step(u)
        total += rewards
    return total.mean()


def test_reinforce_with_torch_learns_to_fly_towards_the_goal():
    torch.manual_seed(0)
    steps = 30
    env = aerograd.VecEnv(64, seed=1, obstacles=0, max_steps=steps)  # every copy ends together
    policy = torch.nn.Linear(16, 3, dtype=torch.float64)
    torch.nn.init.zeros_(policy.weight)
    torch.nn.init.zeros_(policy.bias)
    optimiser = torch.optim.Adam(policy.parameters(), lr=0.02)
    sigma = 0.4
    before = mean_return(aerograd.VecEnv(64, seed=500, obstacles=0, max_steps=steps), policy, steps)
    for iteration in range(60):
        obs, _ = env.reset()
        log_probs, rewards, alive = [], [], []
        running = torch.ones(env.num_envs, dtype=torch.float64)  # 0 once a copy's first episode ended
        for _ in range(steps):
            x = torch.from_numpy(obs.copy())  # the arrays are refilled by the next step
            dist = torch.distributions.Normal(policy(x), sigma)
            u = dist.sample()
            log_probs.append(dist.log_prob(u).sum(dim=1))
            obs, r, terminated, truncated, _ = env.step(u.numpy())
            alive.append(running.clone())
            rewards.append(torch.from_numpy(r.copy()) * running)
            running = running * torch.from_numpy(~(terminated | truncated)).to(torch.float64)
        assert running.sum().item() == 0  # every copy's episode ended by the step limit, or before
        returns = torch.flip(torch.cumsum(torch.flip(torch.stack(rewards), [0]), 0), [0])  # reward to go
        advantages = (returns - returns.mean(dim=1, keepdim=True)) / (returns.std() + 1e-8)
        loss = -(torch.stack(log_probs) * advantages * torch.stack(alive)).mean()
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    after = mean_return(aerograd.VecEnv(64, seed=500, obstacles=0, max_steps=steps), policy, steps)
    # The weights from the goal vector (obs 0-2) to the action grew positive:
    # the policy steers towards the goal, and the return rose.
    assert torch.diagonal(policy.weight[:, :3]).min().item() > 0.5
    assert after > before + 1.0, (before, after)
