"""How many torch threads should a run use? Each command alone and beside a second copy of itself,
with ``threads=1`` and ``threads=2``: the measurement behind ``threads=auto`` (docs/training.md, "Threads").

Every run is the real CLI in its own process. "Beside" starts two identical runs at once (two
training processes sharing the machine, as a sweep or a second experiment does) and reports both.
Run it on an otherwise idle machine.

    python benchmarks/threads.py
    python benchmarks/threads.py --threads 1 2 4 --commands "algo=ppo" "algo=dqn env=breakout total_frames=20000"
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

COMMANDS = ["algo=dqn", "algo=ppo", "algo=dqn env=catch total_frames=20000"]


def start(command: str, threads: int, run_dir: Path) -> subprocess.Popen:
    args = [sys.executable, "-m", "deeprl.train", *command.split(), f"threads={threads}",
            f"hydra.run.dir={run_dir}", "progress=off"]
    return subprocess.Popen(args, stdout=subprocess.DEVNULL)


def run_together(command: str, threads: int, copies: int, out: Path) -> list[dict]:
    """``copies`` runs of ``command`` started at once; each one's training and process seconds."""
    stamp = time.strftime("%H%M%S")
    dirs = [out / f"{command.replace(' ', '_').replace('=', '-')}-t{threads}-x{copies}-{stamp}-{i}" for i in range(copies)]
    began = time.monotonic()
    procs = [start(command, threads, d) for d in dirs]
    ended = []
    for proc in procs:
        if proc.wait() != 0:
            raise SystemExit(f"threads.py: {command} threads={threads} failed (exit {proc.returncode})")
        ended.append(time.monotonic() - began)
    summaries = [json.loads((d / "summary.json").read_text()) for d in dirs]
    return [{"train_s": s["wall_seconds"], "process_s": p, "frames": s["frames"]} for s, p in zip(summaries, ended)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--commands", nargs="+", default=COMMANDS)
    parser.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    parser.add_argument("--out", default="runs/bench-threads")
    args = parser.parse_args()
    out = Path(args.out)
    rows = []
    for command in args.commands:
        for threads in args.threads:
            for copies in (1, 2):
                runs = run_together(command, threads, copies, out)
                rows.append({"command": command, "threads": threads, "copies": copies, "runs": runs})
                shown = " / ".join(f"{r['train_s']:.1f}" for r in runs)
                print(f"{command} threads={threads} {'alone' if copies == 1 else 'beside another'}: "
                      f"training s {shown} ({runs[0]['frames']} frames)", flush=True)
    print("\n| command | threads | alone: training s | beside another run: training s (each) |")
    print("|---|---|---|---|")
    for command in args.commands:
        for threads in args.threads:
            alone, pair = (next(r for r in rows if (r["command"], r["threads"], r["copies"]) == (command, threads, c))
                           for c in (1, 2))
            each = " / ".join(f"{r['train_s']:.1f}" for r in pair["runs"])
            print(f"| `{command}` | {threads} | {alone['runs'][0]['train_s']:.1f} | {each} |")
    out.mkdir(parents=True, exist_ok=True)
    (out / "threads.json").write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
