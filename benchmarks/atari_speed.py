"""Training frames per second of the tuned Atari configs (configs/tuned/{dqn,ppo,a2c}-atari.yaml, rl-zoo's
hyperparameters) on one game: each the real CLI in its own process, a short budget at the config's own
settings, with no periodic evaluation or checkpoint inside it. The figure is the run's last
``train/fps`` (frames per second since the first batch with gradient steps: DQN's 100k warm-up frames,
which only step the emulators, are cut to a quarter of the budget here, so that its update phase is
what is timed). Learning figures at the configs' 10M frames are a GPU's job (benchmarks/gpu.sh).

    python benchmarks/atari_speed.py
    python benchmarks/atari_speed.py --game ALE/Pong-v5 --frames 16384 --algos dqn ppo
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
import time
from importlib.metadata import version
from pathlib import Path

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from deeprl.bench import provenance


def last_fps(run_dir: Path) -> float:
    acc = EventAccumulator(str(run_dir / "tb"), size_guidance={"scalars": 0})
    acc.Reload()
    return acc.Scalars("train/fps")[-1].value


def measure(algo: str, game: str, frames: int, out: Path, threads: int) -> dict:
    run_dir = out / f"{algo}-{game.replace('/', '_')}-{time.strftime('%H%M%S')}"
    overrides = [f"algo={algo}", "env=atari", f"env.id={game}", f"total_frames={frames}", f"threads={threads}",
                 f"eval.interval_frames={10 * frames}", f"checkpoint.interval_frames={10 * frames}", "eval.episodes=1",
                 "eval.video=false", "progress=off"]
    if algo == "dqn":
        overrides.append(f"algo.warmup_frames={frames // 4}")
    subprocess.run([sys.executable, "-m", "deeprl.train", *overrides, f"hydra.run.dir={run_dir}"], check=True,
                   stdout=subprocess.DEVNULL)
    return {"algo": algo, "overrides": " ".join(overrides[3:]), "fps": last_fps(run_dir)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--game", default="ALE/Breakout-v5")
    parser.add_argument("--frames", type=int, default=16384, help="each run's budget (default 16384)")
    parser.add_argument("--algos", nargs="+", default=["dqn", "ppo", "a2c"])
    parser.add_argument("--threads", type=int, default=2, help="torch threads per run (default 2: both of CI's cores)")
    parser.add_argument("--out", default="runs/bench-atari-speed")
    parser.add_argument("--results", default=None, help="the results file (default benchmarks/results/atari-speed-<date>.md)")
    args = parser.parse_args()
    rows = [measure(algo, args.game, args.frames, Path(args.out), args.threads) for algo in args.algos]
    command = shlex.join(["python", "benchmarks/atari_speed.py", *sys.argv[1:]])
    measured = provenance([])
    table = "\n".join(["| algo | tuned config | training frames/s | the run's overrides |", "|---|---|---|---|",
                       *(f"| {r['algo']} | `configs/tuned/{r['algo']}-atari.yaml` | {r['fps']:.0f} | `{r['overrides']}` |"
                         for r in rows)])
    text = (f"# {command}\n\n{measured['date']}; {measured['machine']}; {measured['versions']}, ale-py {version('ale-py')}; "
            f"{args.game}, {args.frames} frames a run, threads={args.threads}\n\n{table}\n")
    path = Path(args.results or f"benchmarks/results/atari-speed-{time.strftime('%Y-%m-%d')}.md")
    path.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
