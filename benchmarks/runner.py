"""One benchmark run: the real CLI in a subprocess (no shared state between runs), timed."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path


def train_once(algo: str, env: str, seed: int, out: str, overrides: list[str], name: str | None = None) -> tuple[dict, float]:
    """``python -m deeprl.train algo=... env=... seed=...`` -> (its summary.json, process seconds), in
    ``out/name`` (default: the algorithm, env, seed and time; runs in parallel need names of their own)."""
    run_dir = Path(out) / (name or f"{algo}-{env}-s{seed}-{time.strftime('%H%M%S')}")
    cmd = [sys.executable, "-m", "deeprl.train", f"algo={algo}", f"env={env}", f"seed={seed}",
           f"hydra.run.dir={run_dir}", "progress=off", *overrides]
    start = time.monotonic()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    seconds = time.monotonic() - start
    return json.loads((run_dir / "summary.json").read_text()), seconds
