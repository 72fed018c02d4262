"""Collection alone, frames/s: PPO's policy (its default network, sampling) stepping CartPole and
Breakout-MinAtar at 32, 256 and 4,096 copies, through TorchRL's collector (``collector.backend=local``)
and deeprl's preallocated one (``collector.backend=preallocated``), in the same process.

    python benchmarks/collection.py --out benchmarks/results/collection-<date>.md [--copies 32 256 4096] [--steps 128]

Each measurement: one batch of ``--steps`` steps of every copy to warm up, then the median of three
batches; no update between them (the weights do not change). One torch thread, as a run's ``threads=auto``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import statistics
import sys
import time
from pathlib import Path

import torch

from deeprl.algos import algorithms
from deeprl.bench import provenance
from deeprl.loops import make_collector
from deeprl.train import resolve_config


def frames_per_second(env: str, copies: int, steps: int, backend: str, algo: str = "ppo", device: str = "cpu") -> float:
    frames = copies * steps
    cfg = resolve_config([f"algo={algo}", f"env={env}", f"env.num_envs={copies}", f"algo.frames_per_batch={frames}",
                          f"algo.minibatch_size={frames}", f"collector.backend={backend}", f"device={device}"])
    cls = algorithms()[algo]
    train_env = cls.make_train_env(cfg, num_envs=copies, seed=0)
    agent = cls(cfg, train_env)
    collector = make_collector(cfg, train_env, agent.collection_policy(), frames * 4)
    batches, times = iter(collector), []
    next(batches)  # warm-up
    for _ in range(3):
        start = time.perf_counter()
        next(batches)
        if torch.cuda.is_initialized():  # on a GPU: the batch's kernels finished, not only launched
            torch.cuda.synchronize()
        times.append(time.perf_counter() - start)
    collector.shutdown()
    return frames / statistics.median(times)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["cartpole", "breakout"])
    parser.add_argument("--copies", nargs="+", type=int, default=[32, 256, 4096])
    parser.add_argument("--steps", type=int, default=128, help="steps of every copy per batch")
    parser.add_argument("--device", default="cpu", help="cpu or cuda")
    parser.add_argument("--out", default="runs/collection.md", help="the markdown table (and a .json beside it)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    rows = []
    for env in args.envs:
        for copies in args.copies:
            row = {"env": env, "copies": copies}
            for backend in ("local", "preallocated"):
                row[backend] = frames_per_second(env, copies, args.steps, backend, device=args.device)
            print(f"{env} x{copies}: TorchRL's collector {row['local']:,.0f} frames/s, preallocated "
                  f"{row['preallocated']:,.0f} ({row['preallocated'] / row['local']:.2f}x)", flush=True)
            rows.append(row)
    measured = provenance([])
    measured["command"] = shlex.join(["python", "benchmarks/collection.py", *(argv if argv is not None else sys.argv[1:])])
    lines = [f"# Collection alone: PPO's policy, frames/s ({measured['date']})", "", f"Command: `{measured['command']}`", "",
             f"Machine: {measured['machine']}. Versions: {measured['versions']}.", "",
             f"{args.steps} steps of every copy per batch; median of 3 batches after one warm-up; one torch thread.", "",
             "| env | copies | TorchRL's collector (local) | preallocated | ratio |", "|---|---:|---:|---:|---:|"]
    lines += [f"| {r['env']} | {r['copies']} | {r['local']:,.0f} | {r['preallocated']:,.0f} | "
              f"{r['preallocated'] / r['local']:.2f} |" for r in rows]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    out.with_suffix(".json").write_text(json.dumps({**measured, "steps": args.steps, "rows": rows}, indent=1))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
