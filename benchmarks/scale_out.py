"""Past one core: what the multi-process paths buy on this machine (docs/scaling.md).

    python benchmarks/scale_out.py atari [--copies 2 4 8] [--steps 400]
    python benchmarks/scale_out.py workers [--seeds 0 1 2] [--workers 1 2] [--backends local ray]

``atari``: random play on ALE/Breakout-v5 through deeprl's Atari pipeline (frame skip 4, so one
agent step is 4 emulator frames), agent steps per second, the copies in a SerialEnv (the run's
process), in a ParallelEnv (one process per copy) and in EnvPool (its C++ threads), in one run;
the first reset and a warm-up rollout are not timed.
``workers``: DQN on CartPole (Gymnasium's, ``env=cartpole_gym``, with configs/tuned/dqn-cartpole.yaml's
keys) with ``collector.workers`` 1 and 2, as local processes or Ray actors (``collector.backend=ray`` on
a Ray instance this script starts, 2 CPUs): training frames/s and seconds to solve, one run at a time.
"""

from __future__ import annotations

import argparse
import json
import time

import torch


def atari(copies: list[int], steps: int) -> list[dict]:
    from deeprl.envs import make_env

    pipelines = {"SerialEnv": {}, "ParallelEnv": {"parallel": True}, "EnvPool": {"backend": "envpool"}}
    rows = []
    for n in copies:
        for name, keys in pipelines.items():
            env = make_env("atari", n, "cpu", seed=0, id="ALE/Breakout-v5", **keys)
            torch.manual_seed(0)
            env.rollout(20, break_when_any_done=False)  # warm-up: process start, first resets
            start = time.perf_counter()
            env.rollout(steps, break_when_any_done=False)
            seconds = time.perf_counter() - start
            env.close()
            rows.append({"copies": n, "env": name,
                         "agent_steps_per_s": round(n * steps / seconds, 1)})
            print(rows[-1], flush=True)
    return rows


def tuned_cartpole_keys() -> list[str]:
    """configs/tuned/dqn-cartpole.yaml's keys as overrides: the tuned pair is (dqn, cartpole), and
    env=cartpole_gym is the same task stepped by Gymnasium."""
    from omegaconf import OmegaConf

    from deeprl.config import CONFIG_DIR, flat_keys

    tuned = OmegaConf.to_container(OmegaConf.load(CONFIG_DIR / "tuned" / "dqn-cartpole.yaml"))
    return [f"{k}={v}".replace(" ", "") for k, v in flat_keys(tuned).items()]


def workers(seeds: list[int], counts: list[int], backends: list[str]) -> list[dict]:
    import deeprl

    if "ray" in backends:  # one instance for every Ray run, started before the clock of any (deeprl reuses it)
        import ray

        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    points = [(b, n) for b in backends for n in counts]
    rows = []
    for seed in seeds:
        for backend, n in points:
            summary = deeprl.learn("dqn", "cartpole_gym", overrides=[
                *tuned_cartpole_keys(), f"seed={seed}", f"collector.workers={n}", f"collector.backend={backend}",
                "eval.video=false", "progress=off", "logger=none", "checkpoint.interval_frames=1000000"],
                run_dir=f"runs/scale-out/dqn-{backend}-w{n}-s{seed}-{int(time.time())}")
            rows.append({"seed": seed, "backend": backend, "workers": n, "solve_seconds": summary.get("solve_seconds"),
                         "solve_frames": summary.get("solve_frames"), "frames": summary["frames"],
                         "wall_seconds": summary["wall_seconds"],
                         "frames_per_s": round(summary["frames"] / summary["wall_seconds"], 1)})
            print(rows[-1], flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=["atari", "workers"])
    parser.add_argument("--copies", type=int, nargs="+", default=[2, 4, 8])
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--backends", nargs="+", choices=["local", "ray"], default=["local"])
    args = parser.parse_args()
    rows = atari(args.copies, args.steps) if args.what == "atari" else workers(args.seeds, args.workers, args.backends)
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
