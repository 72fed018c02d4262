"""What TorchRL's ``env.rollout`` costs per step with an env that does nothing: the floor under
every batched env's throughput figure (``python -m deeprl.bench --sections throughput``).

    python benchmarks/rollout_floor.py [--copies 4096] [--end-prob 0.05]

Each copy ends its episode with probability ``--end-prob`` per step (random-play CartPole lasts
~20 steps), so TorchRL merges a partial reset into almost every step, as it does for CartPole.
"""

from __future__ import annotations

import argparse
import time

import torch
from torchrl.data import Composite, OneHot, Unbounded
from torchrl.envs import EnvBase, TransformedEnv

from deeprl.envs.batched import declare_episode_specs, reset_output, step_output


class DoNothingEnv(EnvBase):
    """Zeros for observations, reward 1, episodes ending at random; deeprl's own bookkeeping."""

    def __init__(self, num_envs: int, end_prob: float):
        super().__init__(batch_size=torch.Size([num_envs]))
        self.observation_spec = Composite(observation=Unbounded(shape=(num_envs, 4)), shape=(num_envs,))
        self.action_spec = OneHot(2, shape=(num_envs, 2), dtype=torch.int64)
        self.reward_spec = Unbounded(shape=(num_envs, 1))
        declare_episode_specs(self, 500)
        self.obs, self.end_prob = torch.zeros(num_envs, 4), end_prob

    def _reset(self, tensordict=None, **kwargs):
        return reset_output(self, {"observation": self.obs}, None if tensordict is None else tensordict.get("_reset", None))

    def _step(self, tensordict):
        N = self.batch_size[0]
        return step_output(self, {"observation": self.obs}, torch.ones(N), torch.rand(N) < self.end_prob)

    def _set_seed(self, seed):
        torch.manual_seed(0 if seed is None else seed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=4096)
    parser.add_argument("--end-prob", type=float, default=0.05)
    parser.add_argument("--steps", type=int, default=100)
    args = parser.parse_args()
    env = TransformedEnv(DoNothingEnv(args.copies, args.end_prob))  # as make_env wraps every env
    env.rollout(10, break_when_any_done=False)
    times = []
    for _ in range(5):
        start = time.perf_counter()
        env.rollout(args.steps, break_when_any_done=False)
        times.append((time.perf_counter() - start) / args.steps)
    median = sorted(times)[2]
    print(f"do-nothing env, {args.copies} copies, episodes ending w.p. {args.end_prob}/step: "
          f"{median * 1e6:.0f} us per step (median of 5), {args.copies / median / 1e6:.2f}M steps/s")


if __name__ == "__main__":
    main()
