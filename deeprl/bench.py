"""``python -m deeprl.bench``: deeprl's speed figures in one table (also markdown and JSON).

Two sections, run by hand on an otherwise idle machine (not in CI):

* **throughput**: env steps per second of each batched env (cartpole, gridworld, the pixel games)
  at batch sizes 1, 64 and 4096, stepping random actions through the TorchRL env (``env.rollout``)
  and through deeprl's tensor steps (``collector.backend=preallocated``'s), with gymnax's beside
  them given ``--jax-python``.
* **solve**: time-to-solve one task (``--task``): CartPole-v1 for DQN, PPO and Rainbow, Pendulum-v1 for
  PPO, SAC and TD3, or CartPole without velocities for recurrent PPO (``cartpole_novel``: its config is
  ``configs/pomdp/recurrent_ppo-cartpole.yaml``, beside sb3-contrib's RecurrentPPO), with deeprl's default configs
  (``configs/tuned/<algo>-<task>.yaml``): the
  wall-clock until a 20-episode deterministic evaluation reaches the env's ``solved_return``
  (475; -200), per seed (median and worst), and each run's peak memory. When the ``bench`` extra
  (stable-baselines3) is installed, SB3 runs the same seeds with rl-zoo's tuned hyperparameters
  in the same benchmark, evaluated the same way (20 deterministic episodes, each copy's first,
  at the same frame interval as deeprl's config). Every run is its own process, one after
  another, and every run of both frameworks gets the same torch thread count (``--threads``,
  default 1, deeprl's ``auto``).

A solve is confirmed by a second evaluation on fresh episodes right after the first that passes,
for both frameworks (``deeprl.run.evaluator.Evaluator.maybe_evaluate``: the first pass is selected on its
noise); the table counts the first solves that did not hold up. For both frameworks the table
gives the time to the first confirmed solve with and without
the time spent evaluating, and the training-only time of SB3's whole rl-zoo budget (its
usual "100k steps" figure).

    python -m deeprl.bench                           # everything, seeds 0 1 2
    python -m deeprl.bench --sections solve --algos ppo --seeds 0 1 2 3 4
    python -m deeprl.bench --sections solve --task pendulum --seeds 0 1 2
    python -m deeprl.bench --sections solve --task cartpole_novel --seeds 1 2 3 4 5
    python -m deeprl.bench --sections throughput --no-sb3
    python -m deeprl.bench --sections throughput --envs cartpole breakout --jax-python ../jax/bin/python  # gymnax beside
    python -m deeprl.bench --sections solve --algos ppo --no-sb3 -- algo.epochs=4   # deeprl with overrides

Overrides after ``--`` apply to deeprl's runs (not SB3's): another config measured the same way,
for instance rl-zoo's own hyperparameters, which compares the frameworks' cost per frame.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

EVAL_EPISODES = 20

# The tasks the solve section runs: deeprl's env, Gymnasium's id for SB3, the algorithms compared.
# "Solved" is each env's own solved_return (CartPole-v1: 475; Pendulum-v1: -200), read from deeprl's config.
TASKS = {
    "cartpole": dict(gym_id="CartPole-v1", algos=("ppo", "dqn", "rainbow")),
    "pendulum": dict(gym_id="Pendulum-v1", algos=("ppo", "sac", "td3")),
    # no solved_return: the comparison is the final evaluation after the budget, and its wall-clock
    "mujoco": dict(gym_id="HalfCheetah-v5", algos=("sac",)),
    # CartPole without velocities (rl-zoo's CartPoleNoVel-v1): deeprl's recurrent PPO (configs/pomdp/recurrent_ppo-cartpole.yaml)
    # beside sb3-contrib's RecurrentPPO, both observing [x, theta] (deeprl.envs.positions_only around SB3's copies)
    "cartpole_novel": dict(gym_id="CartPole-v1", algos=("recurrent_ppo",), env="cartpole",
                           overrides=("+pomdp=recurrent_ppo-cartpole",),
                           wrapper="deeprl.envs:positions_only"),
}

# rl-zoo's tuned hyperparameters (hyperparams/{ppo,dqn,sac,td3}.yml), keyed (algo, task). TD3's
# noise_std is rl-zoo's absolute Gaussian action noise; SB3's other defaults stand (SAC: [256, 256],
# batch 256, one gradient step per frame after 100 random ones).
RL_ZOO = {
    ("ppo", "cartpole"): dict(n_envs=8, n_timesteps=100_000, kwargs=dict(
        n_steps=32, batch_size=256, gae_lambda=0.8, gamma=0.98, n_epochs=20, ent_coef=0.0,
        learning_rate="lin_0.001", clip_range="lin_0.2")),
    ("dqn", "cartpole"): dict(n_envs=1, n_timesteps=50_000, kwargs=dict(
        learning_rate=2.3e-3, batch_size=64, buffer_size=100_000, learning_starts=1000, gamma=0.99,
        target_update_interval=10, train_freq=256, gradient_steps=128, exploration_fraction=0.16,
        exploration_final_eps=0.04, policy_kwargs=dict(net_arch=[256, 256]))),
    ("ppo", "pendulum"): dict(n_envs=4, n_timesteps=100_000, kwargs=dict(
        n_steps=1024, gae_lambda=0.95, gamma=0.9, n_epochs=10, ent_coef=0.0, learning_rate=1e-3,
        clip_range=0.2, use_sde=True, sde_sample_freq=4)),
    ("sac", "pendulum"): dict(n_envs=1, n_timesteps=20_000, kwargs=dict(learning_rate=1e-3)),
    ("td3", "pendulum"): dict(n_envs=1, n_timesteps=20_000, noise_std=0.1, kwargs=dict(
        gamma=0.98, buffer_size=200_000, learning_starts=10_000, gradient_steps=-1, train_freq=(1, "episode"),
        learning_rate=1e-3, policy_kwargs=dict(net_arch=[400, 300]))),
    # rl-zoo's HalfCheetah (mujoco-defaults): SB3's SAC defaults and 10k random steps, over 100k
    # steps here (rl-zoo's budget is 1M); deeprl runs the same budget (total_frames=100000)
    ("sac", "mujoco"): dict(n_envs=1, n_timesteps=100_000, kwargs=dict(learning_starts=10_000)),
}

# rl-zoo's hyperparams/ppo_lstm.yml for CartPoleNoVel-v1, on MlpLstmPolicy's defaults (an LSTM of 256 units per
# role, then [64, 64] tanh layers, orthogonal initialisation)
RL_ZOO[("recurrent_ppo", "cartpole_novel")] = dict(RL_ZOO[("ppo", "cartpole")], baseline="sb3_contrib.RecurrentPPO",
                                                   policy="MlpLstmPolicy")

# Rainbow's baseline is sb3-contrib's QR-DQN (SB3 has no Rainbow): rl-zoo's hyperparams/qrdqn.yml for CartPole-v1
# is its dqn.yml with 10 quantiles
RL_ZOO[("rainbow", "cartpole")] = dict(RL_ZOO[("dqn", "cartpole")], baseline="sb3_contrib.QRDQN", kwargs=dict(
    RL_ZOO[("dqn", "cartpole")]["kwargs"], policy_kwargs=dict(net_arch=[256, 256], n_quantiles=10)))


# ---- throughput ---------------------------------------------------------------------------


def throughput(names: list[str], batch_sizes: list[int], frames: int = 409_600, repeats: int = 3,
               jax_python: str | None = None) -> list[dict]:
    """Random-action steps/s of each env, the median of ``repeats`` loops of ``frames`` frames (50-1000
    steps), three ways: through TorchRL's batched rollout (``env.rollout``, a TensorDict per step,
    stacked), through deeprl's tensor steps (``BatchedEnv.auto_reset_step``: the env's math, its
    bookkeeping and its resets, as collection uses them with ``collector.backend=preallocated``), and
    gymnax's ``jit``-ed, ``vmap``-ed steps with ``jax_python`` (a python with jax and gymnax). Longer
    rollouts measure the allocation of the stacked result (GBs for pixel games at 4096 copies) more
    than the env. ``benchmarks/env_stages.py`` splits these into their stages."""
    import torch

    from deeprl.envs import ENVS, make_env
    from deeprl.envs.batched import BatchedEnv

    rows = []
    for name in names:
        if name not in ENVS:
            print(f"throughput: {name}: not an env here; skipped", flush=True)
            continue
        for n in batch_sizes:
            env = make_env(name, n, seed=0)
            steps = max(50, min(1000, frames // n))
            row = {"env": name, "num_envs": n, "steps": steps * n}
            with torch.no_grad():
                env.rollout(10, break_when_any_done=False)  # warm-up
                seconds = median_seconds(lambda: env.rollout(steps, break_when_any_done=False), repeats)
                row.update(seconds=seconds, steps_per_second=steps * n / seconds)
                base = env.base_env
                if isinstance(base, BatchedEnv) and not len(env.transform):
                    action = random_actions(base, n)  # a fresh random action per step, as gymnax samples its own
                    def tensor_steps():
                        for _ in range(steps):  # each step's output dropped, as a rollout into buffers drops it
                            base.auto_reset_step(action())

                    seconds = median_seconds(tensor_steps, repeats)
                    row["tensor_steps_per_second"] = steps * n / seconds
            if jax_python and name in GYMNAX_IDS:
                row["gymnax_steps_per_second"] = gymnax_steps_per_second(jax_python, name, n, steps, repeats)
            rows.append(row)
            print("throughput: " + f"{name} x{n}: " + ", ".join(
                f"{label} {row[key]:,.0f} steps/s" for key, label in THROUGHPUT_COLUMNS if row.get(key) is not None),
                  flush=True)
    return rows


THROUGHPUT_COLUMNS = [("steps_per_second", "TorchRL rollout"), ("tensor_steps_per_second", "deeprl tensor steps"),
                      ("gymnax_steps_per_second", "gymnax")]
GYMNAX_IDS = {"cartpole": "CartPole-v1", "breakout": "Breakout-MinAtar", "asterix": "Asterix-MinAtar",
              "freeway": "Freeway-MinAtar", "space_invaders": "SpaceInvaders-MinAtar"}

# gymnax's throughput, run by a JAX venv's python (JAX is never deeprl's dependency):
# `python -c GYMNAX id copies steps repeats` prints the median steps/s of a jitted lax.scan over vmapped steps
# (gymnax's steps reset the episodes that end), random actions sampled in the scan
GYMNAX = """
import sys, time, jax, gymnax
name, n, steps, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
env, params = gymnax.make(name)
key = jax.random.PRNGKey(0)
obs, state = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(key, n), params)
def body(state, k):
    ka, ks = jax.random.split(k)
    a = jax.vmap(env.action_space(params).sample)(jax.random.split(ka, n))
    obs, state, r, term, trunc, _ = jax.vmap(env.step, in_axes=(0, 0, 0, None))(jax.random.split(ks, n), state, a, params)
    return state, r.sum()
run = jax.jit(lambda state, key: jax.lax.scan(body, state, jax.random.split(key, steps)))
out = jax.block_until_ready(run(state, key))  # compile
times = []
for i in range(repeats):
    start = time.perf_counter()
    out = jax.block_until_ready(run(out[0], jax.random.PRNGKey(i + 1)))
    times.append(time.perf_counter() - start)
print(n * steps / sorted(times)[len(times) // 2])
"""


def gymnax_steps_per_second(jax_python: str, name: str, n: int, steps: int, repeats: int = 3) -> float | None:
    """gymnax's random-action steps/s of env ``name`` at ``n`` copies, in ``jax_python``'s process (None: it failed)."""
    proc = subprocess.run([jax_python, "-c", GYMNAX, GYMNAX_IDS[name], str(n), str(steps), str(repeats)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        print(f"gymnax {name} x{n}: failed ({(proc.stderr.strip().splitlines() or ['no output'])[-1]})", flush=True)
        return None
    return float(proc.stdout.strip().splitlines()[-1])


def jax_versions(jax_python: str) -> str:
    """The JAX venv's jax and gymnax versions, as its own pip metadata says (gymnax has no ``__version__``)."""
    query = "from importlib.metadata import version as v; print(f\"jax {v('jax')}, gymnax {v('gymnax')}\")"
    return subprocess.run([jax_python, "-c", query], capture_output=True, text=True).stdout.strip()


def random_actions(env, n: int):
    """A function drawing one uniform random action per copy of ``env`` (discrete actions), in the form its
    ``action_spec`` holds it: TorchRL's ``spec.rand()`` costs more than the env's step at 4,096 copies."""
    import torch

    spec, device = env.action_spec, env.device
    if spec.ndim == 2 and spec.shape[-1] == spec.space.n:  # one-hot (CartPole)
        return lambda: torch.nn.functional.one_hot(torch.randint(spec.space.n, (n,), device=device), spec.space.n)
    return lambda: torch.randint(spec.space.n, (n,), device=device)


def median_seconds(loop, repeats: int) -> float:
    """The median wall-clock seconds of ``repeats`` calls of ``loop()``."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        loop()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


# ---- time to solve ------------------------------------------------------------------------


# Runs ``python -m <module> args`` and, at its exit, writes the process's own peak resident
# memory (VmHWM; ru_maxrss would include the forking parent's).
_LAUNCH = """
import atexit, resource, runpy, sys
peak_file, module = sys.argv[1], sys.argv[2]
def _peak():
    try:
        kib = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM"))
    except OSError:
        kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    open(peak_file, "w").write(str(kib))
atexit.register(_peak)
sys.argv = [module, *sys.argv[3:]]
runpy.run_module(module, run_name="__main__", alter_sys=True)
"""


def _run_child(module: str, args: list[str], peak_file: Path) -> tuple[int, float, float]:
    """(exit status, wall seconds, peak resident memory in MiB) of ``python -m module args``."""
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-c", _LAUNCH, str(peak_file), module, *args],
                          stdout=subprocess.DEVNULL, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    seconds = time.monotonic() - start
    peak = int(peak_file.read_text()) / 1024 if peak_file.exists() else float("nan")
    return proc.returncode, seconds, peak


def deeprl_solve(algo: str, task: str, seed: int, out: Path, overrides: list[str] = ()) -> dict:
    run_dir = out / f"deeprl-{algo}-s{seed}"
    code, process_s, peak = _run_child("deeprl.train", [f"algo={algo}", *task_overrides(task), f"seed={seed}",
                                        f"hydra.run.dir={run_dir}", "progress=off", *overrides],
                                       out / f"deeprl-{algo}-s{seed}.peak")
    if code != 0:
        raise SystemExit(f"deeprl.bench: deeprl {algo} seed {seed} failed (exit {code})")
    s = json.loads((run_dir / "summary.json").read_text())
    solved_at = s["solve_seconds"]  # the first evaluation that reached the env's solved_return
    return {"framework": "deeprl", "algo": algo, "seed": seed, "time_to_solve": solved_at,
            "time_to_solve_no_eval": None if solved_at is None else solved_at - s["solve_eval_seconds"],
            "frames_to_solve": s["solve_frames"],
            "final_eval": s["eval_return_mean"],
            "unconfirmed_solves": s.get("unconfirmed_solves", 0),  # first solves a second evaluation did not confirm
            # the whole budget's training time where the run did not stop early
            "budget_train_seconds": None if s["stopped_on_solve"] else s["wall_seconds"] - s["eval_seconds"],
            "peak_mib": peak, "process_seconds": process_s}


def sb3_solve(algo: str, task: str, seed: int, out: Path, eval_interval: int, threads: int) -> dict:
    result = out / f"sb3-{algo}-s{seed}.json"
    code, process_s, peak = _run_child("deeprl.bench", ["--sb3-child", algo, task, str(seed), str(eval_interval),
                                        str(result), str(threads)], out / f"sb3-{algo}-s{seed}.peak")
    if code != 0:
        raise SystemExit(f"deeprl.bench: SB3 {algo} seed {seed} failed (exit {code})")
    return {**json.loads(result.read_text()), "peak_mib": peak, "process_seconds": process_s}


def _sb3_model(algo: str, task: str, env, seed: int):
    """SB3's ``algo`` with rl-zoo's hyperparameters for ``task`` on ``env``."""
    import numpy as np
    from stable_baselines3.common.noise import NormalActionNoise

    spec = RL_ZOO[(algo, task)]
    kwargs = dict(spec["kwargs"])
    for key in ("learning_rate", "clip_range"):  # rl-zoo's "lin_x": x * remaining progress
        if isinstance(kwargs.get(key), str):
            start_value = float(kwargs[key].split("_")[1])
            kwargs[key] = lambda progress, v=start_value: progress * v
    if "noise_std" in spec:
        n = env.action_space.shape[-1]
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n), spec["noise_std"] * np.ones(n))
    return baseline_class(algo, task)(spec.get("policy", "MlpPolicy"), env, seed=seed, verbose=0, device="cpu", **kwargs)


def baseline_class(algo: str, task: str):
    """The SB3 (or sb3-contrib) class that ``algo`` is compared with on ``task``."""
    import importlib

    import stable_baselines3

    module, _, name = RL_ZOO[(algo, task)].get("baseline", f"stable_baselines3.{algo.upper()}").rpartition(".")
    return getattr(stable_baselines3 if module == "stable_baselines3" else importlib.import_module(module), name)


def sb3_child(algo: str, task: str, seed: int, eval_interval: int, result: str, threads: int) -> None:
    """One SB3 run with rl-zoo's hyperparameters over its whole budget, evaluating every
    ``eval_interval`` frames, on deeprl's thread count; records when the first evaluation solved the task."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy

    torch.set_num_threads(threads)
    spec, gym_id, solved = RL_ZOO[(algo, task)], TASKS[task]["gym_id"], _solved_return(task)
    wrapper = _load(TASKS[task]["wrapper"]) if "wrapper" in TASKS[task] else None
    env = make_vec_env(gym_id, n_envs=spec["n_envs"], seed=seed, wrapper_class=wrapper)
    # evaluate_policy spreads the 20 episodes over the 20 copies: each copy's first episode
    eval_env = make_vec_env(gym_id, n_envs=EVAL_EPISODES, seed=seed + 1_000_000, wrapper_class=wrapper)

    class Clock(BaseCallback):
        def __init__(self):
            super().__init__()
            self.start, self.eval_seconds, self.solved, self.unconfirmed = time.monotonic(), 0.0, None, 0
            self.next_eval = eval_interval

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_eval:
                self.next_eval += eval_interval
                t = time.monotonic()
                mean, _ = evaluate_policy(self.model, eval_env, n_eval_episodes=EVAL_EPISODES, deterministic=True)
                if self.solved is None and solved is not None and mean >= solved:
                    # deeprl's rule (deeprl.run.evaluator.Evaluator.maybe_evaluate): a second evaluation on fresh episodes confirms
                    mean, _ = evaluate_policy(self.model, eval_env, n_eval_episodes=EVAL_EPISODES, deterministic=True)
                    self.unconfirmed += mean < solved
                self.eval_seconds += time.monotonic() - t
                if self.solved is None and solved is not None and mean >= solved:
                    elapsed = time.monotonic() - self.start
                    self.solved = {"time_to_solve": elapsed, "time_to_solve_no_eval": elapsed - self.eval_seconds,
                                   "frames_to_solve": self.num_timesteps}
            return True

    clock = Clock()
    model = _sb3_model(algo, task, env, seed)
    model.learn(spec["n_timesteps"], callback=clock)
    budget = time.monotonic() - clock.start - clock.eval_seconds
    final, _ = evaluate_policy(model, eval_env, n_eval_episodes=EVAL_EPISODES, deterministic=True)
    solved = clock.solved or {"time_to_solve": None, "time_to_solve_no_eval": None, "frames_to_solve": None}
    baseline = spec["baseline"].rpartition(".")[2] if "baseline" in spec else None
    Path(result).write_text(json.dumps({"framework": "sb3", "algo": algo, "seed": seed, "baseline": baseline, **solved,
                                        "final_eval": float(final), "budget_train_seconds": budget,
                                        "unconfirmed_solves": int(clock.unconfirmed)}))


def _load(path: str):
    """The object a ``"module:name"`` path names."""
    import importlib

    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)


def task_overrides(task: str) -> list[str]:
    """deeprl's env and config for ``task``: ``env=<name>`` and the task's own overrides."""
    return [f"env={TASKS[task].get('env', task)}", *TASKS[task].get("overrides", ())]


def _solved_return(task: str) -> float | None:
    from deeprl.train import resolve_config

    solved = resolve_config([f"algo={TASKS[task]['algos'][0]}", *task_overrides(task)]).env.solved_return
    return None if solved is None else float(solved)


def _eval_interval(algo: str, task: str, overrides: list[str] = ()) -> int:
    from deeprl.train import resolve_config

    return int(resolve_config([f"algo={algo}", *task_overrides(task), *overrides]).eval.interval_frames)


# ---- the table ------------------------------------------------------------------------------


def _fmt(x, digits=1) -> str:
    return "—" if x is None else f"{x:.{digits}f}"


def summarise(rows: list[dict]) -> list[dict]:
    """Median and worst time-to-solve per (algo, framework); an unsolved seed makes worst '—'."""
    out = []
    for key in sorted({(r["algo"], r["framework"]) for r in rows}):
        group = [r for r in rows if (r["algo"], r["framework"]) == key]
        times = [r["time_to_solve"] for r in group]
        no_eval = [r["time_to_solve_no_eval"] for r in group]
        solved = [t for t in times if t is not None]
        out.append({
            "algo": key[0], "framework": key[1], "seeds": len(group), "solved": len(solved),
            "median_s": statistics.median(solved) if len(solved) == len(group) else None,
            "worst_s": max(solved) if len(solved) == len(group) else None,
            "median_no_eval_s": statistics.median(no_eval) if None not in no_eval else None,
            "budget_train_s": statistics.median(b) if (b := [r["budget_train_seconds"] for r in group if r["budget_train_seconds"]]) else None,
            "peak_mib": max(r["peak_mib"] for r in group),
            "final_eval": [round(r["final_eval"], 1) for r in group],
            # solving evaluations a second one confirmed, of all that reached the solved return
            "held": f"{len(solved)}/{len(solved) + sum(r.get('unconfirmed_solves', 0) for r in group)}",
        })
    return out


def markdown(throughput_rows: list[dict], solve_rows: list[dict], summary: list[dict]) -> str:
    lines = []
    if throughput_rows:
        lines += ["| env | num_envs | " + " | ".join(f"{label}, steps/s" for _, label in THROUGHPUT_COLUMNS) + " |",
                  "|---|---" + "|---" * len(THROUGHPUT_COLUMNS) + "|"]
        lines += [f"| {r['env']} | {r['num_envs']} | " + " | ".join(
            "" if r.get(key) is None else f"{r[key]:,.0f}" for key, _ in THROUGHPUT_COLUMNS) + " |" for r in throughput_rows]
        lines.append("")
    if solve_rows:
        lines += ["| algo | framework | seed | time to solve s | without eval s | frames | unconfirmed solves | "
                  "final eval | full budget, training s | peak MiB |", "|---|---|---|---|---|---|---|---|---|---|"]
        for r in solve_rows:
            lines.append(f"| {r['algo']} | {r['framework']} | {r['seed']} | {_fmt(r['time_to_solve'])} | "
                         f"{_fmt(r['time_to_solve_no_eval'])} | {r['frames_to_solve'] or '—'} | "
                         f"{r.get('unconfirmed_solves', 0)} | {r['final_eval']:.1f} | "
                         f"{_fmt(r['budget_train_seconds'])} | {r['peak_mib']:.0f} |")
        lines += ["", "| algo | framework | solved | median s | worst s | median without eval s | first solves held | "
                  "full budget s | peak MiB |", "|---|---|---|---|---|---|---|---|---|"]
        for s in summary:
            lines.append(f"| {s['algo']} | {s['framework']} | {s['solved']}/{s['seeds']} | {_fmt(s['median_s'])} | "
                         f"{_fmt(s['worst_s'])} | {_fmt(s['median_no_eval_s'])} | {s['held']} | {_fmt(s['budget_train_s'])} | "
                         f"{s['peak_mib']:.0f} |")
        for algo in sorted({s["algo"] for s in summary}):
            ours = next((s for s in summary if s["algo"] == algo and s["framework"] == "deeprl"), None)
            sb3 = next((s for s in summary if s["algo"] == algo and s["framework"] == "sb3"), None)
            if ours and sb3 and ours["median_s"]:
                parts = [f"{algo}: deeprl's median time-to-solve is"]
                # QRDQN or RecurrentPPO where SB3's is not the same class
                theirs = next((f" {r['baseline']}" for r in solve_rows if r["algo"] == algo and r.get("baseline")), "")
                if sb3["median_s"]:
                    parts.append(f"1/{sb3['median_s'] / ours['median_s']:.1f} of SB3's{theirs} time-to-solve,")
                if sb3["budget_train_s"]:
                    parts.append(f"1/{sb3['budget_train_s'] / ours['median_s']:.1f} of SB3's full rl-zoo budget")
                lines += ["", " ".join(parts).rstrip(",") + "."]
    return "\n".join(lines) + "\n"


def parse_arguments(argv: list[str]) -> argparse.Namespace:
    """The command line's arguments (argparse's usage line and exit status 2 on bad ones)."""
    parser = argparse.ArgumentParser(prog="python -m deeprl.bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sections", nargs="+", default=["throughput", "solve"], choices=["throughput", "solve"])
    parser.add_argument("--envs", nargs="+", default=["cartpole", "gridworld", "breakout"])
    parser.add_argument("--batch-sizes", nargs="+", type=int, default=[1, 64, 4096])
    parser.add_argument("--task", default="cartpole", choices=sorted(TASKS),
                        help="the solve section's env: cartpole (ppo, dqn, rainbow), pendulum (ppo, sac, td3), mujoco "
                             "(HalfCheetah-v5: sac) or cartpole_novel (CartPole without velocities: recurrent ppo)")
    parser.add_argument("--algos", nargs="+", default=None, choices=sorted({a for t in TASKS.values() for a in t["algos"]}),
                        help="default: the task's algorithms")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--no-sb3", action="store_true", help="skip Stable-Baselines3 even if installed")
    parser.add_argument("--jax-python", default=None, help="throughput: a python with jax and gymnax installed (a venv "
                                                           "of its own), to step gymnax's envs beside deeprl's")
    parser.add_argument("--threads", type=int, default=1,
                        help="torch threads for every run of both frameworks (default 1, what deeprl's threads=auto uses)")
    parser.add_argument("--out", default="runs/bench", help="directory for runs, bench.md and bench.json")
    parser.add_argument("overrides", nargs="*", help="key=value overrides for deeprl's runs (after --)")
    args = parser.parse_args(argv)
    args.algos = args.algos or list(TASKS[args.task]["algos"])
    if missing := [a for a in args.algos if a not in TASKS[args.task]["algos"]]:
        parser.error(f"--algos: {', '.join(missing)} not compared on {args.task}; expected some of "
                     f"{', '.join(TASKS[args.task]['algos'])}")
    return args


def solve_section(args: argparse.Namespace, intervals: dict[str, int], out: Path) -> list[dict]:
    """Each algorithm's seeds, deeprl then SB3 for each seed, one process after another."""
    try:
        import stable_baselines3  # noqa: F401

        with_sb3 = not args.no_sb3
    except ImportError:
        with_sb3 = False
        print("solve: stable-baselines3 not installed (pip install -e '.[bench]'); deeprl only", flush=True)
    rows: list[dict] = []
    for algo in args.algos:
        for seed in args.seeds:
            runs = [deeprl_solve(algo, args.task, seed, out, [f"threads={args.threads}", *args.overrides])]
            if with_sb3:
                runs.append(sb3_solve(algo, args.task, seed, out, intervals[algo], args.threads))
            for r in runs:
                print(f"solve: {r['framework']} {algo} seed {seed}: time to solve {_fmt(r['time_to_solve'])} s "
                      f"(final eval {r['final_eval']:.1f}, peak {r['peak_mib']:.0f} MiB)", flush=True)
            rows += runs
    return rows


def provenance(argv: list[str]) -> dict[str, str]:
    """What a results file says of where it came from: the command, the date, the machine, the versions."""
    import platform
    import shlex
    from importlib.metadata import PackageNotFoundError, version

    def installed(package: str) -> str:
        try:
            return f"{package} {version(package)}"
        except PackageNotFoundError:
            return f"{package} not installed"

    return {"command": shlex.join(["python", "-m", "deeprl.bench", *argv]), "date": time.strftime("%Y-%m-%d %H:%M"),
            "machine": f"{os.cpu_count()} CPU cores, {platform.platform()}, Python {platform.python_version()}",
            "versions": ", ".join(installed(p) for p in ("torch", "torchrl", "tensordict", "stable-baselines3", "sb3-contrib"))}


def write_solve_report(out: Path, stem: str, command: str, rows: list[dict], **extra) -> str:
    """A solve benchmark's ``<stem>.md`` (its table under the command, date, machine and versions) and
    ``<stem>.json`` (that, the runs, their summary and ``extra``) in ``out``; returns the table."""
    measured = {**provenance([]), "command": command}
    summary = summarise(rows)
    table = markdown([], rows, summary)
    (out / f"{stem}.md").write_text(f"# {command}\n\n{measured['date']}; {measured['machine']}; {measured['versions']}\n\n{table}")
    (out / f"{stem}.json").write_text(json.dumps({**measured, **extra, "rows": rows, "summary": summary}, indent=1))
    return table


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--sb3-child"]:
        algo, task, seed, interval, result, threads = argv[1:7]
        sb3_child(algo, task, int(seed), int(interval), result, int(threads))
        return
    args = parse_arguments(argv)
    # deeprl's eval interval per algo (SB3 evaluates at the same one); a bad override fails here, in
    # one line, before any run
    from deeprl.config import ConfigError

    intervals = {}
    for algo in args.algos if "solve" in args.sections else ():
        try:
            intervals[algo] = _eval_interval(algo, args.task, args.overrides)
        except ConfigError as err:
            raise SystemExit(f"deeprl.bench: algo={algo}: {err}") from None
    out = Path(args.out) / time.strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    from deeprl.config import apply_threads

    apply_threads(args.threads)  # the throughput section runs in this process

    throughput_rows = throughput(args.envs, args.batch_sizes, jax_python=args.jax_python) if "throughput" in args.sections else []
    solve_rows = solve_section(args, intervals, out) if "solve" in args.sections else []
    summary = summarise(solve_rows)
    table = markdown(throughput_rows, solve_rows, summary)
    measured = provenance(argv)
    if args.jax_python and throughput_rows:
        measured["versions"] += ", " + jax_versions(args.jax_python)
    (out / "bench.md").write_text(f"# {measured['command']}\n\n{measured['date']}; {measured['machine']}; {measured['versions']}\n\n{table}")
    (out / "bench.json").write_text(json.dumps(
        {**measured, "throughput": throughput_rows, "task": args.task, "solve": solve_rows, "summary": summary,
         "deeprl_overrides": args.overrides, "threads": args.threads},
        indent=2))
    print("\n" + table + f"\nwritten: {out / 'bench.md'}, {out / 'bench.json'}")


if __name__ == "__main__":
    main()
