"""The cost of each deep algorithm's update: ms per update at its default batch, on 1 thread, and
what that costs per 1,000 collected frames (the default's updates per frame), eager, through
``torch.compile`` (``--compile``) and, on cuda, through CUDA graphs (``--cudagraphs``:
``torch.compile(mode="reduce-overhead")``).

Each algorithm is built from its default config for the task (``configs/tuned/<algo>-<task>.yaml``),
on a batch the way its loop makes one: a minibatch of ``algo.batch_size`` transitions of random
actions (off-policy), or one minibatch of a rollout of the policy with its advantages (on-policy).
The update runs as the loop runs it (the delayed update every ``update_delay``-th), after a warm-up;
the figure is the median of 5 repeats of 50 updates.

    python benchmarks/update_cost.py --out after.json                  # this checkout
    PYTHONPATH=<other checkout> python benchmarks/update_cost.py --out before.json
    python benchmarks/update_cost.py --table before.json after.json    # the markdown table
    python benchmarks/update_cost.py --device cuda --compile --cudagraphs --out cuda.json   # benchmarks/gpu.sh

The JSON is headed by the command, date, machine and versions (``deeprl.bench.provenance``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

CASES = [("dqn", "cartpole"), ("reinforce", "cartpole"), ("a2c", "cartpole"), ("ppo", "cartpole"),
         ("ppo", "pendulum"), ("sac", "pendulum"), ("td3", "pendulum")]


def _batch(agent, env, cfg):
    """A batch of the shape the agent's loop hands its update."""
    import torch

    algo = cfg.algo
    if agent.family == "off_policy":
        steps = -(-algo.batch_size // env.batch_size[0])
        data = env.rollout(steps, break_when_any_done=False).reshape(-1)[: algo.batch_size]
        return data.exclude("episode_reward", "step_count", ("next", "episode_reward"), ("next", "step_count"))
    with torch.no_grad():  # as the collector runs the policy
        data = env.rollout(algo.frames_per_batch // env.batch_size[0], agent.actor, break_when_any_done=False)
    if hasattr(agent, "advantages"):  # the hand-written family
        agent.advantages(data)
    else:  # TorchRL's estimators
        with torch.no_grad():
            agent.estimator(data)
    flat = data.reshape(-1)
    return flat[: flat.shape[0] // agent.minibatches]


MODES = {"eager": None, "compile": {}, "cudagraphs": {"mode": "reduce-overhead"}}  # torch.compile's arguments


def measure(algo: str, task: str, mode: str = "eager", device: str = "cpu", repeats: int = 5, n: int = 50) -> dict:
    import torch

    from deeprl.algos import algorithms
    from deeprl.train import resolve_config

    torch.manual_seed(0)
    cfg = resolve_config([f"algo={algo}", f"env={task}", f"device={device}"])
    cls = algorithms()[algo]
    env = cls.make_train_env(cfg, seed=0)
    agent = cls(cfg, env)
    batch = _batch(agent, env, cfg)
    update = agent.update if MODES[mode] is None else torch.compile(agent.update, **MODES[mode])
    delay = getattr(agent, "update_delay", None)

    def run(count: int, start: int) -> None:
        for i in range(start, start + count):
            update(batch.clone())
            if delay is not None and (i + 1) % delay == 0:
                agent.delayed_update(batch.clone())
        if device != "cpu":
            torch.cuda.synchronize()

    run(10, 0)  # warm-up (and compilation)
    times = []
    for r in range(repeats):
        t0 = time.perf_counter()
        run(n, 10 + r * n)
        times.append((time.perf_counter() - t0) / n * 1000)
    a = cfg.algo
    per_frame = (a.updates_per_batch / a.frames_per_batch if agent.family == "off_policy"
                 else agent.epochs * agent.minibatches / a.frames_per_batch)
    ms = statistics.median(times)
    return {"algo": algo, "task": task, "mode": mode, "device": device, "batch": int(batch.shape[0]),
            "ms_per_update": round(ms, 3), "ms_per_1k_frames": round(ms * per_frame * 1000, 1)}


def table(before: dict, after: dict) -> str:
    rows = ["| algo | task | batch | update | before: ms/update | after: ms/update | before: ms/1k frames | after: ms/1k frames |",
            "|---|---|---|---|---|---|---|---|"]
    index = {(r["algo"], r["task"], r["mode"]): r for r in before["rows"]}
    for r in after["rows"]:
        b = index.get((r["algo"], r["task"], r["mode"]), {})
        rows.append(f"| {r['algo']} | {r['task']} | {r['batch']} | {r['mode']} | {b.get('ms_per_update', '—')} | "
                    f"{r['ms_per_update']} | {b.get('ms_per_1k_frames', '—')} | {r['ms_per_1k_frames']} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="write the figures here (JSON)")
    parser.add_argument("--compile", action="store_true", help="also time the update through torch.compile")
    parser.add_argument("--cudagraphs", action="store_true", help="also time it through CUDA graphs (cuda only)")
    parser.add_argument("--device", default="cpu", help="cpu | cuda")
    parser.add_argument("--algos", nargs="+", help="only these algorithms")
    parser.add_argument("--table", nargs=2, metavar=("BEFORE", "AFTER"), help="print the markdown table of two runs")
    args = parser.parse_args(argv)
    if args.table:
        before, after = (json.load(open(path)) for path in args.table)
        print(table(before, after))
        return
    import torch

    from deeprl.bench import provenance

    torch.set_num_threads(1)
    modes = ["eager", *(["compile"] if args.compile else []), *(["cudagraphs"] if args.cudagraphs else [])]
    rows = []
    for algo, task in CASES:
        for mode in modes if args.algos is None or algo in args.algos else ():
            rows.append(measure(algo, task, mode, args.device))
            print(json.dumps(rows[-1]), flush=True)
    result = {**provenance(sys.argv), "rows": rows}
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
