"""The floor under rl-zoo's table: the least time any torch implementation can take to run a pair
at rl-zoo's hyperparameters (its frames, its copies, its networks, its gradient steps) on this
machine, beside both frameworks' training time per frame and a third of SB3's time to rl-zoo's
mean, from runs of ``benchmarks/rl_zoo.py``.

A pair's floor is the sum of three measured parts, each on one torch thread:
- the env: rl-zoo's copies of the env in a Gymnasium ``SyncVectorEnv`` stepping random actions,
  per frame, times rl-zoo's budget (Box2D's physics, the env's own Python);
- acting: one forward pass of the policy's networks on one step of every copy, without gradients,
  times the budget's steps;
- learning: one gradient step written in the fewest torch calls (the networks' forward passes, the
  loss, ``backward``, the gradients' clipping where rl-zoo clips, Adam), times the gradient steps
  rl-zoo's hyperparameters make over the budget (SB3's rules: DQN's ``gradient_steps=-1`` is one per
  frame collected, PPO makes ``n_epochs`` passes of minibatches over each rollout, SAC and TD3 one
  per frame after ``learning_starts``, TD3's actor every second).

Nothing else is counted: no replay buffer, no advantage estimate, no logging, no evaluation. So an
implementation at rl-zoo's hyperparameters cannot beat the floor. The same algorithm with the same
hyperparameters needs, in expectation, as many frames to rl-zoo's mean as SB3 did: where the floor
over SB3's frames to the mean is above a third of SB3's time to it, the goal "at most a third of
SB3's time" is out of reach without other hyperparameters (fewer frames, fewer or cheaper gradient
steps).

    python benchmarks/rl_zoo_floor.py --zoo benchmarks/results/rl-zoo-*-2026-12-25.json

Writes benchmarks/results/rl-zoo-floor-<date>.md and .json.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from rl_zoo import PAIRS, Pair, make_one  # noqa: E402

from deeprl.bench import provenance  # noqa: E402

ENV_FRAMES = 20_000  # random frames timed per pair's env


def seconds_per_call(fn, calls: int = 200, repeats: int = 5) -> float:
    """Median over ``repeats`` of the mean seconds of ``calls`` calls of ``fn``, after a warm-up."""
    for _ in range(20):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - start) / calls)
    return statistics.median(times)


def env_seconds_per_frame(pair: Pair, copies: int) -> float:
    import gymnasium as gym

    env = gym.vector.SyncVectorEnv([lambda: make_one(pair)] * copies)
    env.reset(seed=0)
    env.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(ENV_FRAMES // copies):
        env.step(env.action_space.sample())
    seconds = (time.perf_counter() - start) / (ENV_FRAMES // copies * copies)
    env.close()
    return seconds


def gradient_steps(pair: Pair) -> int:
    """The gradient steps rl-zoo's hyperparameters make over its budget, by SB3's rules."""
    h = pair.sb3
    if pair.algo == "ppo":
        rollout = h.get("n_steps", 2048) * h.get("n_envs", 1)
        return pair.budget // rollout * h.get("n_epochs", 10) * -(-rollout // h.get("batch_size", 64))
    train_freq, steps = h.get("train_freq", 1), h.get("gradient_steps", 1)
    steps = train_freq if steps == -1 else steps  # -1: as many as frames collected since the last
    return (pair.budget - h.get("learning_starts", 100)) // train_freq * steps


def mlp(sizes, activation):
    import torch.nn as nn

    layers = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers += [nn.Linear(a, b)] + ([activation()] if i < len(sizes) - 2 else [])
    return nn.Sequential(*layers)


def step_and_act(pair: Pair, obs_dim: int, actions: int, continuous: bool):
    """(one gradient step, one acting forward pass on rl-zoo's copies), in plain torch."""
    import types

    import torch

    h = pair.sb3
    copies = h.get("n_envs", 1)
    batch = h.get("batch_size", 64 if pair.algo == "ppo" else 256)
    if pair.algo == "ppo":
        batch = min(batch, h.get("n_steps", 2048) * copies)
    x = types.SimpleNamespace(
        h=h, obs_dim=obs_dim, actions=actions, continuous=continuous, batch=batch, gamma=h.get("gamma", 0.99),
        hidden=h.get("policy_kwargs", {}).get("net_arch", [64, 64] if pair.algo == "ppo" else [256, 256]),
        s=torch.randn(batch, obs_dim), s2=torch.randn(batch, obs_dim), r=torch.randn(batch), d=torch.zeros(batch),
        now=torch.randn(copies, obs_dim))
    return {"dqn": dqn_parts, "ppo": ppo_parts, "sac": sac_parts, "td3": td3_parts}[pair.algo](x)


def dqn_parts(x):
    import copy

    import torch
    import torch.nn as nn
    import torch.nn.functional as F

    q = mlp([x.obs_dim, *x.hidden, x.actions], nn.ReLU)
    target, opt = copy.deepcopy(q), torch.optim.Adam(q.parameters())
    a = torch.randint(x.actions, (x.batch, 1))

    def step():
        with torch.no_grad():
            y = x.r + x.gamma * (1 - x.d) * target(x.s2).max(-1).values
        loss = F.smooth_l1_loss(q(x.s).gather(1, a).squeeze(1), y)
        opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(q.parameters(), 10.0)  # SB3's max_grad_norm for DQN
        opt.step()

    def act():
        with torch.no_grad():
            return q(x.now).argmax(-1)

    return step, act


def ppo_parts(x):
    import torch
    import torch.nn as nn
    import torch.nn.functional as F

    # SB3's MlpPolicy: separate tanh networks for the policy and the value
    pi = mlp([x.obs_dim, *x.hidden, 2 * x.actions if x.continuous else x.actions], nn.Tanh)
    vf = mlp([x.obs_dim, *x.hidden, 1], nn.Tanh)
    params = [*pi.parameters(), *vf.parameters()]
    opt = torch.optim.Adam(params)
    a = torch.randn(x.batch, x.actions) if x.continuous else torch.randint(x.actions, (x.batch,))
    old, advantage, target = torch.randn(x.batch), torch.randn(x.batch), torch.randn(x.batch)

    def dist(obs):
        out = pi(obs)
        if x.continuous:
            mean, log_std = out.chunk(2, -1)
            return torch.distributions.Independent(torch.distributions.Normal(mean, log_std.exp()), 1)
        return torch.distributions.Categorical(logits=out)

    def step():
        p = dist(x.s)
        ratio = (p.log_prob(a) - old).exp()
        policy = -torch.min(ratio * advantage, ratio.clamp(0.8, 1.2) * advantage).mean()
        loss = policy + 0.5 * F.mse_loss(vf(x.s).squeeze(-1), target) - x.h.get("ent_coef", 0.0) * p.entropy().mean()
        opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(params, x.h.get("max_grad_norm", 0.5))
        opt.step()

    def act():
        with torch.no_grad():
            return dist(x.now).sample(), vf(x.now)

    return step, act


def critics_parts(x, actor_out: int):
    """What SAC and TD3 share: an actor, two critics on (s, a), their targets, the critics' step."""
    import copy

    import torch
    import torch.nn as nn
    import torch.nn.functional as F

    x.actor = mlp([x.obs_dim, *x.hidden, actor_out], nn.ReLU)
    x.critics = nn.ModuleList(mlp([x.obs_dim + x.actions, *x.hidden, 1], nn.ReLU) for _ in range(2))
    x.targets, x.target_actor = copy.deepcopy(x.critics), copy.deepcopy(x.actor)
    x.actor_opt, critic_opt = torch.optim.Adam(x.actor.parameters()), torch.optim.Adam(x.critics.parameters())
    x.a = torch.rand(x.batch, x.actions) * 2 - 1
    tau = x.h.get("tau", 0.005)

    def q(nets, obs, action):
        both = torch.cat([obs, action], -1)
        return torch.min(nets[0](both), nets[1](both)).squeeze(-1)

    def polyak(online, target):
        with torch.no_grad():
            for p, t in zip(online.parameters(), target.parameters()):
                t.lerp_(p, tau)

    def critic_step(y):
        both = torch.cat([x.s, x.a], -1)
        loss = sum(F.mse_loss(c(both).squeeze(-1), y) for c in x.critics)
        critic_opt.zero_grad()
        loss.backward()
        critic_opt.step()

    x.q, x.polyak, x.critic_step = q, polyak, critic_step
    return x


def sac_parts(x):
    import torch

    x = critics_parts(x, 2 * x.actions)
    log_alpha = torch.zeros((), requires_grad=True)
    alpha_opt = torch.optim.Adam([log_alpha])

    def sample(obs):  # the tanh-squashed Gaussian and its log-density
        mean, log_std = x.actor(obs).chunk(2, -1)
        std = log_std.clamp(-20, 2).exp()
        u = mean + std * torch.randn_like(mean)
        log_p = torch.distributions.Normal(mean, std).log_prob(u).sum(-1)
        return u.tanh(), log_p - (1 - u.tanh().pow(2) + 1e-6).log().sum(-1)

    def step():
        alpha = log_alpha.exp().detach()
        with torch.no_grad():
            a2, log_p2 = sample(x.s2)
            y = x.r + x.gamma * (1 - x.d) * (x.q(x.targets, x.s2, a2) - alpha * log_p2)
        x.critic_step(y)
        a_new, log_p = sample(x.s)
        actor_loss = (alpha * log_p - x.q(x.critics, x.s, a_new)).mean()
        x.actor_opt.zero_grad()
        actor_loss.backward()
        x.actor_opt.step()
        alpha_loss = -(log_alpha * (log_p.detach() - x.actions)).mean()  # toward the entropy -dim(A)
        alpha_opt.zero_grad()
        alpha_loss.backward()
        alpha_opt.step()
        x.polyak(x.critics, x.targets)

    def act():
        with torch.no_grad():
            return sample(x.now)[0]

    return step, act


def td3_parts(x):
    import torch

    x = critics_parts(x, x.actions)
    calls = [0]

    def step():
        with torch.no_grad():
            noise = (0.2 * torch.randn_like(x.a)).clamp(-0.5, 0.5)
            a2 = (x.target_actor(x.s2).tanh() + noise).clamp(-1, 1)
            y = x.r + x.gamma * (1 - x.d) * x.q(x.targets, x.s2, a2)
        x.critic_step(y)
        calls[0] += 1
        if calls[0] % 2 == 0:  # the delayed actor and targets
            actor_loss = -x.critics[0](torch.cat([x.s, x.actor(x.s).tanh()], -1)).mean()
            x.actor_opt.zero_grad()
            actor_loss.backward()
            x.actor_opt.step()
            x.polyak(x.critics, x.targets)
            x.polyak(x.actor, x.target_actor)

    def act():
        with torch.no_grad():
            return x.actor(x.now).tanh()

    return step, act


def measure(pair: Pair) -> dict:
    import gymnasium as gym

    copies = pair.sb3.get("n_envs", 1)
    env = make_one(pair)
    obs_dim = int(gym.spaces.flatdim(env.observation_space))
    continuous = isinstance(env.action_space, gym.spaces.Box)
    actions = env.action_space.shape[0] if continuous else int(env.action_space.n)
    env.close()
    step, act = step_and_act(pair, obs_dim, actions, continuous)
    per_frame = env_seconds_per_frame(pair, copies)
    act_s, step_s, steps = seconds_per_call(act), seconds_per_call(step), gradient_steps(pair)
    parts = {"env": per_frame * pair.budget, "acting": act_s * pair.budget / copies, "learning": step_s * steps}
    return {"pair": f"{pair.algo}-{pair.env_id}", "budget": pair.budget, "copies": copies, "gradient_steps": steps,
            "env_us_per_frame": per_frame * 1e6, "act_ms": act_s * 1e3, "step_ms": step_s * 1e3,
            **{f"{k}_seconds": v for k, v in parts.items()}, "floor_seconds": sum(parts.values())}


def zoo_runs(paths: list[str]) -> dict[str, list[dict]]:
    """Each pair's runs (both frameworks) in rl_zoo.py's results files."""
    runs: dict[str, list[dict]] = {}
    for path in paths:
        for name, rows in json.loads(Path(path).read_text())["rows"].items():
            runs.setdefault(name, []).extend(rows)
    return runs


def ms_per_frame(runs: list[dict]) -> str:
    """Training seconds per frame over the runs (evaluation left out), in ms."""
    return f"{1e3 * sum(r['train_seconds'] for r in runs) / sum(r['frames'] for r in runs):.2f}" if runs else "—"


def table(rows: list[dict], zoo: dict[str, list[dict]]) -> str:
    """The floor over rl-zoo's budget and per frame beside each framework's training time per frame, and the
    floor over the frames SB3 took to rl-zoo's mean (the same algorithm with the same hyperparameters needs as
    many, in expectation) beside a third of SB3's time to it (over the seeds that reached it)."""
    lines = ["| pair | copies | gradient steps | env µs/frame | acting ms/call | gradient step ms | "
             "floor over the budget s (env + acting + learning) | ms/frame: floor, deeprl, SB3 | "
             "SB3's times to rl-zoo's mean s (frames) | floor over SB3's median frames to it s | "
             "a third of SB3's median time to it s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        runs = zoo.get(r["pair"], [])
        sb3 = [x for x in runs if x["framework"] == "sb3"]
        per_frame = (f"{1e3 * r['floor_seconds'] / r['budget']:.2f}, "
                     f"{ms_per_frame([x for x in runs if x['framework'] == 'deeprl'])}, {ms_per_frame(sb3)}")
        shown = ", ".join("never" if x["time_to_mean"] is None else f"{x['time_to_mean']:.0f} ({x['frames_to_mean']:,})"
                          for x in sb3) or "—"
        reached = [x for x in sb3 if x["time_to_mean"] is not None]
        floor_then = third = "—"
        if reached:
            frames = statistics.median(x["frames_to_mean"] for x in reached)
            floor_then = f"{r['floor_seconds'] * frames / r['budget']:.0f}"
            third = f"{statistics.median(x['time_to_mean'] for x in reached) / 3:.0f}"
        lines.append(f"| {r['pair']} | {r['copies']} | {r['gradient_steps']:,} | {r['env_us_per_frame']:.1f} | "
                     f"{r['act_ms']:.3f} | {r['step_ms']:.2f} | {r['floor_seconds']:.0f} ({r['env_seconds']:.0f} + "
                     f"{r['acting_seconds']:.0f} + {r['learning_seconds']:.0f}) | {per_frame} | {shown} | {floor_then} | "
                     f"{third} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    import torch

    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pairs", nargs="+", default=list(PAIRS), choices=list(PAIRS))
    parser.add_argument("--zoo", nargs="*", default=[], help="rl_zoo.py's results (.json): both frameworks' times beside")
    parser.add_argument("--results", default=str(Path(__file__).parent / "results"))
    parser.add_argument("--name", default="rl-zoo-floor")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    torch.manual_seed(0)
    rows = [measure(PAIRS[name]) for name in args.pairs]
    measured = {**provenance([]), "command": " ".join(["python", "benchmarks/rl_zoo_floor.py", *argv])}
    text = table(rows, zoo_runs(args.zoo))
    stem = Path(args.results) / f"{args.name}-{time.strftime('%Y-%m-%d')}"
    stem.with_suffix(".md").write_text(f"# {measured['command']}\n\n{measured['date']}; {measured['machine']}; "
                                       f"{measured['versions']}\n\n{text}")
    stem.with_suffix(".json").write_text(json.dumps({**measured, "rows": rows}, indent=1))
    print(text)


if __name__ == "__main__":
    main()
