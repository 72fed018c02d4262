"""What installing deeprl costs, from a fresh clone into a fresh virtual environment, with pip's cache off:
the time and disk size of torch, of the core install (``pip install -e .``), of the test extra, and of
``all``; and between the last two, the fast test tier (``pytest``) with only the test extra installed, as a
contributor without EnvPool, Ray, MLflow, W&B or MuJoCo runs it.

    python benchmarks/install.py                 # writes benchmarks/results/install-<date>.md
    python benchmarks/install.py --skip-tests    # the installs only

It clones the repository's committed HEAD (``git clone``), so uncommitted changes are not measured."""

import argparse
import datetime
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from deeprl.bench import provenance

REPO = Path(__file__).resolve().parent.parent


def run(command: list[str], cwd: Path, env: dict, check: bool = True) -> tuple[float, str]:
    start = time.monotonic()
    proc = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)
    if check and proc.returncode != 0:
        sys.exit(f"install.py: {' '.join(command)} failed:\n{proc.stdout[-3000:]}{proc.stderr[-3000:]}")
    return time.monotonic() - start, proc.stdout + proc.stderr


def megabytes(path: Path) -> int:
    return int(subprocess.run(["du", "-sm", str(path)], capture_output=True, text=True).stdout.split()[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--skip-tests", action="store_true", help="measure the installs only")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="deeprl-install-"))
    clone = work / "deeprl"
    subprocess.run(["git", "clone", "-q", str(REPO), str(clone)], check=True)
    subprocess.run([sys.executable, "-m", "venv", str(clone / ".venv")], check=True)
    bin_dir = clone / ".venv" / "bin"
    env = {**os.environ, "PIP_NO_CACHE_DIR": "1", "PATH": f"{bin_dir}:{os.environ['PATH']}", "VIRTUAL_ENV": str(clone / ".venv")}
    env.pop("PYTHONPATH", None)
    run(["python", "-m", "pip", "install", "-q", "--upgrade", "pip"], clone, env)
    rows, tests = [], ""
    for what, command in [("torch", "pip install torch==2.13.0"), ("core", "pip install -e ."),
                          ("test extra", 'pip install -e ".[test]"'), ("all", 'pip install -e ".[all]"')]:
        if what == "all" and not args.skip_tests:
            seconds, tests = run(["python", "-m", "pytest", "--durations=15"], clone, env, check=False)
            rows.append(("`pytest` (the fast tier, with the test extra only)", f"{seconds:.0f}", "—"))
        seconds, _ = run([part.strip('"') for part in command.split()], clone, env)
        rows.append((f"`{command}`", f"{seconds:.0f}", f"{megabytes(clone / '.venv'):,}"))
    versions = subprocess.run(["python", "-c", "import torch, torchrl, tensordict; print(torch.__version__, torchrl.__version__, "
                               "tensordict.__version__)"], cwd=clone, env=env, capture_output=True, text=True).stdout.split()
    date = datetime.date.today().isoformat()
    table = "\n".join(f"| {a} | {b} | {c} |" for a, b, c in rows)
    summary = "\n".join(line for line in tests.splitlines() if re.search(r"passed|failed|skipped|slowest|^\d+\.\d+s", line))
    out = REPO / "benchmarks" / "results" / f"install-{date}.md"
    out.write_text(
        f"# Installing deeprl ({date}; `python benchmarks/install.py`)\n\n"
        f"A fresh clone and virtual environment, pip's cache off, each step after the one above it. Machine: "
        f"{provenance([])['machine']}; torch {versions[0]}, "
        f"torchrl {versions[1]}, tensordict {versions[2]}. Download times depend on the network.\n\n"
        f"| step | s | virtual environment, MB |\n|---|---|---|\n{table}\n"
        + (f"\nThe fast tier with the test extra only (`--durations=15`):\n\n```\n{summary}\n```\n" if summary else ""))
    print(out.read_text())


if __name__ == "__main__":
    main()
