"""Where a batched torch env's steps go, one stage at a time: random-action steps/s of CartPole and
Breakout-MinAtar at 32, 256 and 4,096 copies, from the env's own math up to TorchRL's stacked
rollout, with each lever on or off, and gymnax beside it (a JAX venv of its own; JAX is never a
dependency of deeprl).

    python benchmarks/env_stages.py --out benchmarks/results/env-stages-<date>.md \
        [--jax-python /path/to/jax-venv/bin/python] [--copies 32 256 4096] [--envs cartpole breakout]

The stages, each a loop of ``--frames`` frames (median of 3), random actions drawn every step in all of them:

- ``math``: the env's ``advance`` alone (no resets, no bookkeeping);
- ``auto-reset``: ``BatchedEnv.auto_reset_step``: the math, the episode bookkeeping, and a fresh start for the
  copies whose episode ended (what ``step_and_maybe_reset`` does, on tensors);
- ``auto-reset into buffers``: the same, each step written into ``[T, N]`` buffers allocated once
  (``deeprl.envs.batched.Rollout``: a collection of T steps without per-step allocation);
- ``torchrl step_and_maybe_reset``: TorchRL's step, done handling and partial reset, one TensorDict per step;
- ``torchrl rollout``: ``env.rollout``, the above stacked into one TensorDict (what
  ``python -m deeprl.bench --sections throughput`` measured before);
- the levers: ``compile_math`` (``torch.compile`` of ``advance`` and ``restart``) under the stages above, and
  TorchRL's own ``env.compile()`` (``torch.compile`` of ``step_and_maybe_reset``) under the rollout;
- ``gymnax``: ``jax.jit`` of a ``lax.scan`` over ``vmap``-ed ``env.step`` (gymnax's steps reset themselves).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

import torch

from deeprl.bench import GYMNAX_IDS, gymnax_steps_per_second, jax_versions, median_seconds, provenance, random_actions
from deeprl.envs import make_env
from deeprl.envs.batched import Rollout
from deeprl.envs.cartpole import CartPoleEnv


def timed(loop, steps: int, repeats: int = 3) -> float:
    """The median seconds of ``loop(steps)`` over ``repeats`` runs, after one warm-up run of 10 steps."""
    def synchronised(k):
        loop(k)
        if torch.cuda.is_initialized():  # on a GPU: the steps' kernels finished, not only launched
            torch.cuda.synchronize()

    synchronised(10)
    return median_seconds(lambda: synchronised(steps), repeats)


def stage_loops(env, act) -> dict:
    """Each stage as ``loop(k)``: ``k`` random-action steps of ``env`` (make_env's) or its base env."""
    base = env.base_env
    rollouts = {}

    def into_buffers(k):
        rollouts.setdefault(k, Rollout(base, k)).collect(lambda observations: act())

    def math(k):
        for _ in range(k):
            base.advance(act())

    def auto_reset(k):
        for _ in range(k):
            base.auto_reset_step(act())

    def step_and_maybe_reset(k):
        td = env.reset()
        for _ in range(k):
            td["action"] = act()
            _, td = env.step_and_maybe_reset(td)

    # math last: stepped without resets, every game ends and stays ended (the others restart theirs)
    loops = {"auto-reset": auto_reset, "auto-reset into buffers": into_buffers,
             "torchrl step_and_maybe_reset": step_and_maybe_reset,
             "torchrl rollout": lambda k: env.rollout(k, break_when_any_done=False), "math": math}
    if isinstance(base, CartPoleEnv):  # CartPole's math without resets runs its carts off into NaNs: no figure
        del loops["math"]
    return loops


def torch_stages(name: str, n: int, steps: int, device: str = "cpu") -> list[dict]:
    rows = []

    def row(stage: str, lever: str, seconds: float, compile_seconds: float | None = None) -> None:
        rows.append({"env": name, "copies": n, "stage": stage, "lever": lever, "steps_per_second": n * steps / seconds,
                     "compile_seconds": compile_seconds})
        print(f"{name} x{n} {stage} [{lever}]: {n * steps / seconds:,.0f} steps/s", flush=True)

    with torch.no_grad():
        for lever in ("eager", "compile_math"):
            env = make_env(name, n, device, seed=0)
            act = random_actions(env.base_env, n)
            compile_seconds = None
            if lever == "compile_math":
                start = time.perf_counter()
                env.base_env.compile_math()
                env.reset()
                for _ in range(3):  # compiles advance, and restart where a copy's episode ended
                    env.base_env.auto_reset_step(act())
                compile_seconds = time.perf_counter() - start
            for stage, loop in stage_loops(env, act).items():
                env.reset()  # each stage from fresh episodes: random play's episode lengths, and its restarts
                row(stage, lever, timed(loop, steps), compile_seconds)
        env = make_env(name, n, device, seed=0)
        start = time.perf_counter()
        env.compile(warmup=2)  # TorchRL's lever: torch.compile of step_and_maybe_reset, after two eager calls
        env.rollout(10, break_when_any_done=False)
        row("torchrl rollout", "torchrl env.compile", timed(lambda k: env.rollout(k, break_when_any_done=False), steps),
            time.perf_counter() - start)
    return rows


def gymnax_stage(jax_python: str, name: str, n: int, steps: int) -> list[dict]:
    rate = gymnax_steps_per_second(jax_python, name, n, steps)
    if rate is None:
        return []
    print(f"{name} x{n} gymnax: {rate:,.0f} steps/s", flush=True)
    return [{"env": name, "copies": n, "stage": "gymnax", "lever": "jax.jit(lax.scan(vmap(step)))",
             "steps_per_second": rate, "compile_seconds": None}]


def markdown(rows: list[dict], measured: dict) -> str:
    lines = [f"# Batched env steps/s, stage by stage ({measured['date']})", "",
             f"Command: `{measured['command']}`", "", f"Machine: {measured['machine']}. Versions: {measured['versions']}.",
             "", "Random actions; steps/s are env steps (copies x steps) per second, median of 3 loops. "
             "`compile_math`: torch.compile of the env's `advance` and `restart`; compile s: the first calls' seconds.",
             "", "| env | copies | stage | lever | steps/s | compile s |", "|---|---:|---|---|---:|---:|"]
    for r in rows:
        c = "" if r["compile_seconds"] is None else f"{r['compile_seconds']:.1f}"
        lines.append(f"| {r['env']} | {r['copies']} | {r['stage']} | {r['lever']} | {r['steps_per_second']:,.0f} | {c} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["cartpole", "breakout"], choices=sorted(GYMNAX_IDS))
    parser.add_argument("--copies", nargs="+", type=int, default=[32, 256, 4096])
    parser.add_argument("--frames", type=int, default=409_600, help="frames per loop (50 to 1,000 steps)")
    parser.add_argument("--jax-python", default=None, help="a python with jax and gymnax installed: gymnax beside")
    parser.add_argument("--device", default="cpu", help="cpu or cuda: where the torch envs step (gymnax: its own default)")
    parser.add_argument("--out", default="runs/env-stages.md", help="the markdown table (and a .json beside it)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)  # one core per measurement, as the solve benchmarks run
    rows = []
    for name in args.envs:
        for n in args.copies:
            steps = max(50, min(1000, args.frames // n))
            rows += torch_stages(name, n, steps, args.device)
            if args.jax_python:
                rows += gymnax_stage(args.jax_python, name, n, steps)
    measured = provenance([])
    measured["command"] = shlex.join(["python", "benchmarks/env_stages.py", *(argv if argv is not None else sys.argv[1:])])
    if args.jax_python:
        measured["versions"] += ", " + jax_versions(args.jax_python)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(markdown(rows, measured))
    out.with_suffix(".json").write_text(json.dumps({**measured, "rows": rows}, indent=1))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
