"""collector.backend=ray: collection workers as Ray actors on a local Ray head limited to 2 CPUs
(started here as docs/scaling.md says, and stopped after), the learner in the run's process."""

import os
import re
import secrets
import socket
import subprocess
import sys
import time

import pytest
import torch
from conftest import TINY, kill_a_worker_at_the_first_checkpoint, read_summary, require, resume_past_the_last_checkpoint, run_cli, scalars

ray = require("ray")

from tensordict.nn import TensorDictModule, TensorDictSequential  # noqa: E402

from deeprl.config import ConfigError  # noqa: E402
from deeprl.loops import make_collector  # noqa: E402
from deeprl.train import resolve_config  # noqa: E402

RAY = [*TINY, "env=cartpole_gym", "collector.backend=ray", "collector.workers=2", "eval.video=false"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def head():
    """``ray start --head`` with 2 CPUs on a free port (Ray 2.61 wants an auth token: one for this
    module, in the environment the runs inherit); ``ray stop`` afterwards."""
    port, saved = free_port(), os.environ.get("RAY_AUTH_TOKEN")
    os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)
    ray_cli = [sys.executable, "-m", "ray.scripts.scripts"]
    started = subprocess.run([*ray_cli, "start", "--head", f"--port={port}", "--num-cpus=2", "--include-dashboard=false",
                              "--disable-usage-stats"], capture_output=True, text=True, timeout=120)
    assert started.returncode == 0, started.stderr
    try:
        yield f"127.0.0.1:{port}"
    finally:
        if ray.is_initialized():
            ray.shutdown()
        subprocess.run([*ray_cli, "stop", "--force"], capture_output=True, timeout=120)
        if saved is None:
            os.environ.pop("RAY_AUTH_TOKEN")
        else:
            os.environ["RAY_AUTH_TOKEN"] = saved


@pytest.mark.slow
@pytest.mark.parametrize("sync", ["true", "false"])
def test_dqn_trains_with_two_ray_workers_and_resumes(tmp_path, head, sync):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *RAY, f"ray.address={head}", f"collector.sync={sync}")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert summary["frames"] == 512 and summary["updates"] > 0 and summary["episodes"] > 0
    curves = scalars(run_dir)
    assert sorted({step for step, _ in curves["eval/episode_return"]}) == [256, 512]  # periodic, then the final one
    assert curves["train/episode_return"][-1][0] == 512
    resumed = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert resumed.returncode == 0, resumed.stderr
    assert read_summary(run_dir)["frames"] == 768
    assert sorted({step for step, _ in scalars(run_dir)["eval/episode_return"]}) == [256, 512, 768]


@pytest.mark.slow
def test_the_weights_pushed_after_an_update_are_the_ones_the_ray_workers_act_with(head):
    from deeprl.algos import algorithms

    cfg = resolve_config(["env=cartpole_gym", "env.num_envs=2", "collector.backend=ray", "collector.workers=2",
                          f"ray.address={head}", "algo.frames_per_batch=32"])
    linear = torch.nn.Linear(4, 2)
    torch.nn.init.zeros_(linear.weight)  # the action is the bias's argmax, whatever the observation
    policy = TensorDictSequential(
        TensorDictModule(linear, in_keys=["observation"], out_keys=["logits"]),
        TensorDictModule(lambda logits: torch.nn.functional.one_hot(logits.argmax(-1), 2), ["logits"], ["action"]),
    )
    collector = make_collector(cfg, None, policy, 32 * 4, algorithms()["dqn"].make_train_env, seed=0)
    try:
        batches = iter(collector)
        for favoured in (0, 1, 0):
            with torch.no_grad():
                linear.bias.copy_(torch.tensor([1.0, -1.0]) if favoured == 0 else torch.tensor([-1.0, 1.0]))
            collector.update_policy_weights_()
            batch = next(batches)
            assert batch.shape == (2, 16)  # two workers' copies side by side, as one process collects them
            assert (batch["action"].argmax(-1) == favoured).all()
    finally:
        collector.shutdown()


@pytest.mark.slow
def test_an_unreachable_ray_address_stops_the_run_in_one_line_within_its_timeout(tmp_path):
    start = time.monotonic()
    proc = run_cli("deeprl.train", f"hydra.run.dir={tmp_path / 'run'}", *RAY, "ray.address=10.255.255.1:6379",
                   "ray.connect_timeout=3")
    assert time.monotonic() - start < 60
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    # a silent host, or one whose port answers but is no Ray head (this machine's network answers every connect)
    assert len(lines) == 1 and re.match(r"deeprl: error: ray.address: (nothing|no Ray head) answers at "
                                        r"10\.255\.255\.1:6379 within 3 s", lines[0]), proc.stderr
    assert (tmp_path / "run" / "config.yaml").exists()  # what the run wrote before the error stays


@pytest.mark.parametrize("overrides, message", [
    (["collector.backend=ray", "ray.address=head-node"], "ray.address: expected null (a Ray instance here), auto or"),
    (["collector.backend=ray", "ray.num_cpus=0"], "ray.num_cpus: expected a number > 0, got 0"),
    (["collector.backend=cluster"], "collector.backend: expected one of local, ray, preallocated, got 'cluster'"),
])
def test_bad_ray_settings_are_refused_in_one_line(overrides, message):
    with pytest.raises(ConfigError) as err:
        resolve_config(overrides)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_without_ray_installed_the_backend_names_the_extra(monkeypatch):
    import importlib.util

    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "ray" else find_spec(name, *a))
    with pytest.raises(ConfigError, match=r"^collector.backend: ray needs Ray, which is not installed: pip install -e "
                                          r"'\.\[ray\]'$"):
        resolve_config(["collector.backend=ray"])


@pytest.mark.slow
def test_a_killed_ray_worker_stops_the_run_in_one_line_and_the_last_checkpoint_resumes(tmp_path, head):
    def actors(run):  # Ray's worker processes are the raylet's children, not the run's
        found = subprocess.run(["pgrep", "-f", "ray::Collector"], capture_output=True, text=True)
        return [int(pid) for pid in found.stdout.split()]

    line = kill_a_worker_at_the_first_checkpoint(tmp_path / "run", actors, "collector.backend=ray", "collector.workers=2",
                                                 f"ray.address={head}")
    assert line.startswith("deeprl: error: collection Ray worker ("), line
    resume_past_the_last_checkpoint(tmp_path / "run")


@pytest.mark.slow
def test_a_ray_instance_the_run_starts_listens_on_loopback_only(tmp_path):
    import json

    from nan_networks import LOOPBACK, listening_sockets

    before = set(listening_sockets())
    seen = tmp_path / "listening.json"
    proc = run_cli("deeprl.train", f"hydra.run.dir={tmp_path / 'run'}", *RAY, "network._target_=nan_networks.ListensAt",
                   f"+network.path={seen}")  # no ray.address: a Ray instance on this machine, for this run
    assert proc.returncode == 0, proc.stderr
    recorded = json.loads(seen.read_text())
    # the run's process and those it started: Ray's servers (GCS, raylet, its workers), and the weights'
    # way to the actors (TorchRL's default opens a torch TCPStore, which torch binds to every interface)
    opened = {s: pid for s, pid in recorded["listening"].items() if s not in before and pid in recorded["family"]}
    assert any(pid != recorded["run"] for pid in opened.values()), "the run's Ray instance opened no listening socket"
    exposed = sorted(s for s in opened if s.rpartition(":")[0] not in LOOPBACK)
    assert not exposed, f"the run listens beyond loopback: {exposed}"  # Ray's default: the primary interface, or all
