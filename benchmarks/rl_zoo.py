"""deeprl against rl-baselines3-zoo's published table (DLR-RM/rl-baselines3-zoo, benchmark.md), on
Gymnasium envs through env=gym, with its tuned configs (configs/tuned/<algo>-<env id>.yaml: rl-zoo's
hyperparameters in deeprl's units), beside Stable-Baselines3 with rl-zoo's hyperparameters
(hyperparams/<algo>.yml) in the same sitting.

For each pair and seed, one process after another on one torch thread each:
- deeprl trains to its budget (at most rl-zoo's), evaluating every ``interval`` frames on 20 greedy
  episodes (each copy's first), with ``env.solved_return`` at rl-zoo's mean: the time to its first
  confirmed reach of that mean (a second evaluation on fresh episodes confirms it), evaluation
  time included and apart;
- SB3 the same, its evaluations at the same frames, the same confirmation, and it stops there (its
  time to the mean is what is compared; where it never reaches it, it trains to rl-zoo's budget);
- then each final policy (deeprl's at its budget, SB3's at its budget where it never reached the
  mean) plays rl-zoo's number of evaluation episodes (its ``eval_episodes`` column), deterministic,
  on 256 copies, each playing a number of episodes fixed before it starts (:func:`final_returns`):
  the mean and std of their returns, beside rl-zoo's row.

The table's rows were made on older versions of some envs (LunarLander-v2 and
LunarLanderContinuous-v2, where Gymnasium has v3 now): the current version runs, and the table says
which beside the row.

    python benchmarks/rl_zoo.py --pairs dqn-Acrobot-v1 --seeds 10 11 12
    python benchmarks/rl_zoo.py --seeds 10 11 12                # every pair
    python benchmarks/rl_zoo.py --pairs ppo-Acrobot-v1 --no-sb3

Writes benchmarks/results/<name>-<date>.md and .json (``--name``, default rl-zoo), after every run;
needs the ``bench``, ``box2d`` and ``minigrid`` extras.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from deeprl.bench import _run_child, provenance
from deeprl.config.composition import tuned_for_id

EVAL_EPISODES = 20  # each periodic evaluation's episodes, for both frameworks (deeprl's eval.episodes)


@dataclass(frozen=True)
class Pair:
    """One row of rl-zoo's table and how each framework runs it."""

    algo: str
    env_id: str  # what runs here (Gymnasium's current version)
    zoo_id: str  # the table's id
    mean: float
    std: float
    budget: int  # rl-zoo's n_timesteps
    episodes: int  # rl-zoo's eval_episodes
    interval: int  # frames between evaluations, both frameworks
    sb3: dict  # rl-zoo's hyperparams/<algo>.yml entry
    wrappers: tuple[str, ...] = ()  # rl-zoo's env_wrapper (deeprl: env.wrappers)
    imports: tuple[str, ...] = ()  # modules that register the id
    deeprl: tuple[str, ...] = field(default=())  # overrides beside the tuned config


_NET256 = dict(net_arch=[256, 256])
PAIRS = {f"{p.algo}-{p.env_id}": p for p in [
    Pair("dqn", "Acrobot-v1", "Acrobot-v1", -76.639, 11.752, 100_000, 1932, 5_000, dict(
        learning_rate=6.3e-4, batch_size=128, buffer_size=50_000, learning_starts=0, gamma=0.99,
        target_update_interval=250, train_freq=4, gradient_steps=-1, exploration_fraction=0.12,
        exploration_final_eps=0.1, policy_kwargs=_NET256)),
    Pair("ppo", "Acrobot-v1", "Acrobot-v1", -73.506, 18.201, 1_000_000, 2013, 16_384, dict(
        normalize=True, n_envs=16, n_steps=256, gae_lambda=0.94, gamma=0.99, n_epochs=4, ent_coef=0.0)),
    Pair("dqn", "MountainCar-v0", "MountainCar-v0", -100.849, 9.925, 120_000, 1487, 5_000, dict(
        learning_rate=4e-3, batch_size=128, buffer_size=10_000, learning_starts=1000, gamma=0.98,
        target_update_interval=600, train_freq=16, gradient_steps=8, exploration_fraction=0.2,
        exploration_final_eps=0.07, policy_kwargs=_NET256)),
    Pair("dqn", "LunarLander-v3", "LunarLander-v2", 154.382, 79.241, 100_000, 200, 5_000, dict(
        learning_rate=6.3e-4, batch_size=128, buffer_size=50_000, learning_starts=0, gamma=0.99,
        target_update_interval=250, train_freq=4, gradient_steps=-1, exploration_fraction=0.12,
        exploration_final_eps=0.1, policy_kwargs=_NET256)),
    Pair("ppo", "LunarLander-v3", "LunarLander-v2", 242.119, 31.823, 1_000_000, 369, 32_768, dict(
        n_envs=16, n_steps=1024, batch_size=64, gae_lambda=0.98, gamma=0.999, n_epochs=4, ent_coef=0.01)),
    Pair("sac", "MountainCarContinuous-v0", "MountainCarContinuous-v0", 94.679, 1.134, 50_000, 1443, 2_500, dict(
        learning_rate=3e-4, buffer_size=50_000, batch_size=512, ent_coef=0.1, train_freq=32, gradient_steps=32,
        gamma=0.9999, tau=0.01, learning_starts=0, use_sde=True, policy_kwargs=dict(log_std_init=-3.67, net_arch=[64, 64]))),
    Pair("td3", "MountainCarContinuous-v0", "MountainCarContinuous-v0", 93.483, 0.075, 300_000, 2275, 10_000, dict(
        learning_rate=1e-3, batch_size=256, train_freq=1, gradient_steps=1, noise_type="ornstein-uhlenbeck",
        noise_std=0.5, policy_kwargs=dict(net_arch=[400, 300]))),
    Pair("ppo", "MountainCarContinuous-v0", "MountainCarContinuous-v0", 88.343, 2.572, 20_000, 633, 1_000, dict(
        normalize=True, n_envs=1, batch_size=256, n_steps=8, gamma=0.9999, learning_rate=7.77e-5, ent_coef=0.00429,
        clip_range=0.1, n_epochs=10, gae_lambda=0.9, max_grad_norm=5, vf_coef=0.19, use_sde=True,
        policy_kwargs=dict(log_std_init=-3.29, ortho_init=False))),
    Pair("sac", "LunarLanderContinuous-v3", "LunarLanderContinuous-v2", 260.390, 65.467, 500_000, 672, 10_000, dict(
        batch_size=256, learning_rate="lin_7.3e-4", buffer_size=1_000_000, ent_coef="auto", gamma=0.99, tau=0.01,
        train_freq=1, gradient_steps=1, learning_starts=10_000, policy_kwargs=dict(net_arch=[400, 300]))),
    Pair("ppo", "MiniGrid-DoorKey-5x5-v0", "MiniGrid-DoorKey-5x5-v0", 0.964, 0.006, 100_000, 14956, 4_096, dict(
        normalize=True, n_envs=8, n_steps=128, batch_size=64, gae_lambda=0.95, gamma=0.99, n_epochs=10, ent_coef=0.0,
        learning_rate=2.5e-4, clip_range=0.2), wrappers=("minigrid.wrappers:FlatObsWrapper",), imports=("minigrid",)),
]}


def make_one(pair: Pair):
    """One copy of the pair's env, as both frameworks see it (rl-zoo's wrappers around it)."""
    import importlib

    import gymnasium as gym

    for module in pair.imports:
        importlib.import_module(module)
    env = gym.make(pair.env_id)
    for path in pair.wrappers:
        module, _, name = path.partition(":")
        env = getattr(importlib.import_module(module), name)(env)
    return env


def final_returns(act, pair: Pair, seed: int, copies: int = 256) -> tuple[float, float]:
    """Mean and std of ``pair.episodes`` deterministic episodes on ``copies`` copies of the env in a
    Gymnasium vector env (seeded 10**6 + 10**4 x seed + i): copy ``i`` plays its first ``k_i``
    episodes, the ``k_i`` fixed before it starts and summing to ``pair.episodes`` (never the first
    episodes to finish, which favour short ones); ``act`` takes a batch of observations."""
    import gymnasium as gym
    import numpy as np

    n = min(copies, pair.episodes)
    wanted = np.array([pair.episodes // n + (i < pair.episodes % n) for i in range(n)])
    env = gym.vector.SyncVectorEnv([lambda: make_one(pair)] * n, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    observation, _ = env.reset(seed=[1_000_000 + 10_000 * seed + i for i in range(n)])
    running, played, returns = np.zeros(n), np.zeros(n, int), []
    while (played < wanted).any():
        observation, reward, terminated, truncated, _ = env.step(act(observation))
        counting = played < wanted
        running += np.where(counting, reward, 0.0)
        ended = (terminated | truncated) & counting
        returns += running[ended].tolist()
        running[ended], played = 0.0, played + ended
    env.close()
    return float(np.mean(returns)), float(np.std(returns))


# ---- deeprl ---------------------------------------------------------------------------------


def deeprl_run(pair: Pair, seed: int, out: Path, overrides: list[str]) -> dict:
    run_dir = out / f"deeprl-{pair.algo}-{pair.env_id}-s{seed}"
    keys = [f"algo={pair.algo}", "env=gym", f"env.id={pair.env_id}", f"seed={seed}", f"hydra.run.dir={run_dir}",
            "progress=off", "logger=none", "eval.video=false", "threads=1", f"env.solved_return={pair.mean}",
            f"eval.episodes={EVAL_EPISODES}", f"eval.interval_frames={pair.interval}", "eval.stop_on_solve=false",
            *pair.deeprl, *overrides]
    if tuned_for_id(pair.algo, pair.env_id) is None:  # deeprl's defaults, at rl-zoo's budget
        keys.insert(3, f"total_frames={pair.budget}")
    code, seconds, peak = _run_child("deeprl.train", keys, out / f"{run_dir.name}.peak")
    if code != 0:
        raise SystemExit(f"rl_zoo: deeprl {pair.algo} {pair.env_id} seed {seed} failed (exit {code}): {run_dir}")
    s = json.loads((run_dir / "summary.json").read_text())
    child = subprocess.run([sys.executable, __file__, "--deeprl-final", f"{pair.algo}-{pair.env_id}", str(seed), str(run_dir)],
                           capture_output=True, text=True, check=True)
    mean, std = json.loads(child.stdout.strip().splitlines()[-1])
    return {"framework": "deeprl", "seed": seed, "time_to_mean": s["solve_seconds"],
            "time_to_mean_no_eval": None if s["solve_seconds"] is None else s["solve_seconds"] - s["solve_eval_seconds"],
            "frames_to_mean": s["solve_frames"], "frames": s["frames"], "train_seconds": s["wall_seconds"] - s["eval_seconds"],
            "final_mean": mean, "final_std": std, "peak_mib": peak, "process_seconds": seconds}


def deeprl_final(name: str, seed: int, run_dir: str) -> None:
    import torch

    import deeprl

    torch.set_num_threads(1)
    agent = deeprl.load(run_dir, trust_run_code=True)  # this benchmark's own run (env.imports, env.wrappers)
    print(json.dumps(final_returns(lambda batch: agent.act(batch), PAIRS[name], seed)))


# ---- Stable-Baselines3 ----------------------------------------------------------------------


def sb3_run(pair: Pair, seed: int, out: Path, limit: float | None = None) -> dict:
    result = out / f"sb3-{pair.algo}-{pair.env_id}-s{seed}.json"
    code, seconds, peak = _run_child("rl_zoo", ["--sb3-child", f"{pair.algo}-{pair.env_id}", str(seed), str(result),
                                                str(limit or 0)],
                                     out / f"{result.stem}.peak")
    if code != 0:
        raise SystemExit(f"rl_zoo: SB3 {pair.algo} {pair.env_id} seed {seed} failed (exit {code})")
    return {**json.loads(result.read_text()), "peak_mib": peak, "process_seconds": seconds}


def sb3_envs(pair: Pair, seed: int, gamma: float, normalize: bool, n_envs: int):
    """The training env (rl-zoo's n_envs copies) and the evaluation env (20 copies: each copy's first episode)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    env = make_vec_env(lambda: make_one(pair), n_envs=n_envs, seed=seed)
    eval_env = make_vec_env(lambda: make_one(pair), n_envs=EVAL_EPISODES, seed=seed + 1_000_000)
    if normalize:  # rl-zoo's normalize: true is VecNormalize of observations and rewards
        env = VecNormalize(env, gamma=gamma)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    return env, eval_env


def sb3_clock(pair: Pair, evaluate, limit: float | None = None):
    """SB3's callback that evaluates every ``pair.interval`` frames and keeps the first confirmed reach of rl-zoo's mean;
    with ``limit``, it stops SB3 after that many seconds of training (a budget this machine cannot run in a sitting)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Clock(BaseCallback):
        def __init__(self):
            super().__init__()
            self.start, self.eval_seconds, self.reached, self.next_eval = time.monotonic(), 0.0, None, pair.interval
            self.cut = False

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_eval:
                self.next_eval += pair.interval
                t = time.monotonic()
                mean = evaluate(self.model)
                if self.reached is None and mean >= pair.mean:  # deeprl's rule: a second evaluation confirms
                    mean = evaluate(self.model)
                self.eval_seconds += time.monotonic() - t
                if self.reached is None and mean >= pair.mean:
                    elapsed = time.monotonic() - self.start
                    self.reached = {"time_to_mean": elapsed, "time_to_mean_no_eval": elapsed - self.eval_seconds,
                                    "frames_to_mean": self.num_timesteps}
            self.cut = bool(limit) and time.monotonic() - self.start - self.eval_seconds > limit
            return self.reached is None and not self.cut  # SB3 stops where it first reaches rl-zoo's mean: its time is what is compared

    return Clock()


def sb3_child(name: str, seed: int, result: str, limit: float = 0.0) -> None:
    """One SB3 run with rl-zoo's hyperparameters over rl-zoo's budget, evaluating as deeprl does."""
    import numpy as np
    import torch
    from stable_baselines3 import DQN, PPO, SAC, TD3
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise

    torch.set_num_threads(1)
    pair = PAIRS[name]
    kwargs = dict(pair.sb3)
    n_envs, normalize = kwargs.pop("n_envs", 1), kwargs.pop("normalize", False)
    if isinstance(kwargs.get("learning_rate"), str):  # rl-zoo's "lin_x": x times the remaining progress
        start = float(kwargs["learning_rate"].split("_")[1])
        kwargs["learning_rate"] = lambda progress: progress * start
    env, eval_env = sb3_envs(pair, seed, kwargs.get("gamma", 0.99), normalize, n_envs)
    if kwargs.pop("noise_type", None) == "ornstein-uhlenbeck":  # rl-zoo's exp_manager: sigma noise_std per action
        actions = env.action_space.shape[0]
        kwargs["action_noise"] = OrnsteinUhlenbeckActionNoise(np.zeros(actions), kwargs.pop("noise_std") * np.ones(actions))

    def evaluate(model):
        if normalize:
            eval_env.obs_rms = env.obs_rms
        return evaluate_policy(model, eval_env, n_eval_episodes=EVAL_EPISODES, deterministic=True)[0]

    model = {"dqn": DQN, "ppo": PPO, "sac": SAC, "td3": TD3}[pair.algo]("MlpPolicy", env, seed=seed, verbose=0, device="cpu", **kwargs)
    clock = sb3_clock(pair, evaluate, limit)
    model.learn(pair.budget, callback=clock)
    train = time.monotonic() - clock.start - clock.eval_seconds
    def act(batch):
        action, _ = model.predict(env.normalize_obs(batch) if normalize else batch, deterministic=True)
        return action

    # at its budget, where it never reached rl-zoo's mean; none where it stopped there or at the time limit
    mean, std = final_returns(act, pair, seed) if clock.reached is None and not clock.cut else (None, None)
    reached = clock.reached or {"time_to_mean": None, "time_to_mean_no_eval": None, "frames_to_mean": None}
    Path(result).write_text(json.dumps({"framework": "sb3", "seed": seed, **reached, "frames": model.num_timesteps,
                                        "train_seconds": train, "final_mean": mean, "final_std": std,
                                        "cut_at_seconds": limit if clock.cut else None}))


# ---- the table ------------------------------------------------------------------------------


def _fmt(x, digits=1) -> str:
    return "—" if x is None else f"{x:.{digits}f}"


def table(rows: dict[str, list[dict]]) -> str:
    lines = ["| pair | run here (table's id) | rl-zoo mean ± std (budget, episodes) | framework | seed | final mean ± std | "
             "≥ mean − std | time to rl-zoo's mean s (no eval) | frames to it | training s |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, runs in rows.items():
        p = PAIRS[name]
        version = p.env_id if p.zoo_id == p.env_id else f"{p.env_id} ({p.zoo_id})"
        for r in runs:
            final, ok = "stopped at the mean", "—"
            if r.get("cut_at_seconds"):
                final = f"stopped at the time limit ({r['cut_at_seconds']:.0f} s of training, {r['frames']:,} frames)"
            if r["final_mean"] is not None:
                final = f"{r['final_mean']:.3g} ± {r['final_std']:.3g}"
                ok = "yes" if r["final_mean"] >= p.mean - p.std else "no"
            lines.append(f"| {p.algo} | {version} | {p.mean:g} ± {p.std:g} ({p.budget:,}, {p.episodes}) | {r['framework']} | "
                         f"{r['seed']} | {final} | {ok} | {_fmt(r['time_to_mean'])} "
                         f"({_fmt(r['time_to_mean_no_eval'])}) | {r['frames_to_mean'] or '—'} | {r['train_seconds']:.0f} |")
    lines += ["", "| pair | framework | final means | reached rl-zoo's mean | median time to it s |", "|---|---|---|---|---|"]
    for name, runs in rows.items():
        for framework in ("deeprl", "sb3"):
            group = [r for r in runs if r["framework"] == framework]
            if not group:
                continue
            times = [r["time_to_mean"] for r in group if r["time_to_mean"] is not None]
            median = _fmt(statistics.median(times)) if len(times) == len(group) else "— (not every seed)"
            finals = ", ".join(_fmt(r["final_mean"], 3) for r in group)
            lines.append(f"| {name} | {framework} | {finals} | "
                         f"{len(times)}/{len(group)} | {median} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--deeprl-final"]:
        return deeprl_final(argv[1], int(argv[2]), argv[3])
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pairs", nargs="+", default=list(PAIRS), choices=list(PAIRS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[10, 11, 12])
    parser.add_argument("--no-sb3", action="store_true")
    parser.add_argument("--sb3-seconds", type=float, default=None,
                        help="stop each SB3 run after this much training (where rl-zoo's budget does not fit a sitting)")
    parser.add_argument("--out", default="runs/rl_zoo")
    parser.add_argument("--results", default=str(Path(__file__).parent / "results"))
    parser.add_argument("--name", default="rl-zoo", help="the results files' name, before the date")
    parser.add_argument("overrides", nargs="*", help="key=value overrides for deeprl's runs (after --)")
    args = parser.parse_args(argv)
    # the SB3 runs are this file's --sb3-child, run as a module (deeprl.bench's launcher measures a module's peak memory)
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(Path(__file__).parent), os.environ.get("PYTHONPATH")]))
    out = Path(args.out) / time.strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    stem = Path(args.results) / f"{args.name}-{time.strftime('%Y-%m-%d')}"
    measured = {**provenance([]), "command": " ".join(["python", "benchmarks/rl_zoo.py", *argv])}
    rows: dict[str, list[dict]] = {}
    for name in args.pairs:
        for seed in args.seeds:
            runs = [deeprl_run(PAIRS[name], seed, out, args.overrides)]
            if not args.no_sb3:
                runs.append(sb3_run(PAIRS[name], seed, out, args.sb3_seconds))
            for r in runs:
                print(f"rl_zoo: {name} {r['framework']} seed {seed}: final {_fmt(r['final_mean'], 3)}, "
                      f"rl-zoo's mean reached after {_fmt(r['time_to_mean'])} s", flush=True)
            rows.setdefault(name, []).extend(runs)
            text = table(rows)  # written after every run: a long benchmark stopped early keeps what it measured
            stem.with_suffix(".md").write_text(f"# {measured['command']}\n\n{measured['date']}; {measured['machine']}; "
                                               f"{measured['versions']}\n\n{text}")
            stem.with_suffix(".json").write_text(json.dumps({**measured, "rows": rows}, indent=1))
    print("\n" + table(rows) + f"\nwritten: {stem}.md, {stem}.json")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--sb3-child"]:
        sb3_child(sys.argv[2], int(sys.argv[3]), sys.argv[4], *map(float, sys.argv[5:6]))
    else:
        main()
