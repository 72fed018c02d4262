"""``collector.backend=ray``: the collection workers are Ray actors (TorchRL's ``RayCollector``,
through ``Collector(backend="ray")``), on this machine or on a cluster's nodes; the learner, its
replay buffer, its checkpoints and its logs stay in this process.

    ray get-auth-token --generate                  # once, on the head; copy ~/.ray/auth_token to every node
    ray start --head --port=6379                   # on the head
    ray start --address=<head>:6379                # on each worker node
    python -m deeprl.train algo=dqn collector.backend=ray collector.workers=8 ray.address=auto   # on the head
"""

from __future__ import annotations

import functools
import logging
import os
import socket
import subprocess
import sys

import torch
from tensordict import TensorDict
from torchrl.collectors import Collector, RayWeightUpdater

from deeprl.config import ConfigError
from deeprl.config.devices import LOCAL_ONLY


def connect_ray(ray_cfg) -> None:
    """Join the cluster at ``ray.address`` (or start a Ray instance on this machine when it is null);
    a head that does not answer within ``ray.connect_timeout`` seconds, or refuses this client, stops
    the run in one line. Ray stays up for the rest of the process (another run in it reuses it) and
    the instance started here stops when the process exits."""
    import ray

    if ray.is_initialized():
        return
    address = ray_cfg.address
    if address is not None:
        check_head_answers(address, ray_cfg.connect_timeout)
    elif os.environ.get(LOCAL_ONLY) != "0":
        print(f"deeprl: note: the Ray instance started here listens on every interface ({LOCAL_ONLY} is not 0 "
              "when Ray is imported); set it to 0 before importing torchrl to keep it on 127.0.0.1", flush=True)
    try:
        # address "local": a new instance for this run, even where `ray start` left a cluster on this machine
        # (ray.init() with no address would join that one)
        ray.init(address=address or "local", include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING)
    except (ConnectionError, RuntimeError, ray.exceptions.RayError) as err:
        raise ConfigError(f"ray.address: could not join the Ray cluster at {address}: {first_line(err)}") from None


def check_head_answers(address: str, timeout: float) -> None:
    """Raise a one-line :class:`ConfigError` unless a Ray client joins ``address`` within ``timeout``
    seconds. ``ray.init`` takes no timeout (it retries a silent head for ~20 s, printing a line a
    second), so a child process tries first, under one."""
    if address != "auto":  # a closed port or an unknown host answers at once
        host, _, port = address.rpartition(":")
        try:
            socket.create_connection((host, int(port)), timeout=timeout).close()
        except OSError as err:
            raise ConfigError(f"ray.address: nothing answers at {address} within {timeout:g} s "
                              f"({err.strerror or type(err).__name__}); is the head started (ray start --head)?") from None
    probe = (f"import logging, ray; ray.init(address={address!r}, include_dashboard=False, log_to_driver=False, "
             "logging_level=logging.ERROR); ray.shutdown()")
    try:
        tried = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise ConfigError(f"ray.address: no Ray head answers at {address} within {timeout:g} s "
                          "(ray.connect_timeout); is the head started (ray start --head)?") from None
    if tried.returncode != 0:
        errors = [line for line in tried.stderr.splitlines() if "Error" in line] or tried.stderr.splitlines() or ["?"]
        raise ConfigError(f"ray.address: could not join the Ray cluster at {address}: {errors[-1].strip()}")


def first_line(err: BaseException) -> str:
    return str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__


def learner_batch(batch, device, sync: bool):
    """A batch from the actors, on the learner's device. A synchronous batch is the workers' batches
    stacked, ``[workers, copies, T]``: as ``[workers * copies, T]`` it is what one process (or the
    local workers) collects."""
    return (batch.reshape(-1, batch.shape[-1]) if sync else batch).to(device)


# make_collector's arguments that RayCollector does not take: each actor's own collector gets them
INNER_COLLECTOR_KEYS = ("auto_register_policy_transforms", "compile_policy", "cudagraph_policy")


class ObjectStoreWeights(RayWeightUpdater):
    """TorchRL's Ray weight updater, bound to the collector it registers with: the learner's weights
    go to the actors through Ray's object store (``ray.put``) and an actor call, on Ray's own channels.

    Used when the run starts Ray on this machine. TorchRL's default for Ray (``RayWeightSyncScheme``)
    opens a torch.distributed ``TCPStore`` in the learner for the actors to meet at, and torch binds
    its server to every interface (no host argument; TorchRL builds it, so its ``master_listen_fd``
    can't be given), without authentication. Ray's own servers keep to 127.0.0.1 here
    (:func:`deeprl.config.devices.keep_local_ray_local`), so this way nothing listens beyond it. On
    a cluster (``ray.address``) the default scheme stays: the nodes must reach the learner."""

    def __init__(self):  # the collector calls the class with no arguments, then registers itself
        pass

    def register_collector(self, collector) -> None:
        super().register_collector(collector)
        RayWeightUpdater.__init__(self, collector.policy_weights, collector.remote_collectors,
                                  collector.max_weight_update_interval)

    def _maybe_map_weights(self, server_weights):
        if isinstance(server_weights, torch.nn.Module):  # update_policy_weights_(policy): its weights, once in the store
            import ray

            return ray.put(TensorDict.from_module(server_weights).data)
        return server_weights


def ray_collector(cfg, worker_envs: list, policy, collector_keys: dict):
    """TorchRL's Ray collector: one actor per entry of ``worker_envs``, each reserving ``ray.num_cpus``
    CPUs and ``ray.num_gpus`` GPUs. ``collector_keys`` are the local collector's own arguments; those
    of each actor's inner collector travel in ``collector_kwargs``."""
    connect_ray(cfg.ray)
    inner = {k: collector_keys[k] for k in INNER_COLLECTOR_KEYS}
    keys = {k: v for k, v in collector_keys.items() if k not in (*INNER_COLLECTOR_KEYS, "device", "storing_device")}
    collector = Collector(
        worker_envs, policy, backend="ray", num_collectors=len(worker_envs), sync=cfg.collector.sync,
        backend_options={
            "collector_kwargs": [dict(inner) for _ in worker_envs],
            # Ray gives an actor OMP_NUM_THREADS = its CPUs, so the workers' torch threads fit their reservation.
            # No restarts (Ray's default, said here because the loop relies on it): a dead worker stays dead,
            # so the collector's count of the workers that answer tells the run it died (deeprl/loops/__init__.py)
            "remote_configs": {"num_cpus": cfg.ray.num_cpus, "num_gpus": cfg.ray.num_gpus, "max_restarts": 0},
            "postproc": functools.partial(learner_batch, device=collector_keys["device"], sync=cfg.collector.sync),
            **({"weight_updater": ObjectStoreWeights} if cfg.ray.address is None else {}),
        },
        **keys,
    )
    collector.update_policy_weights_(policy)  # the actors' weights are the learner's from here on (TorchRL asks for it)
    return collector


__all__ = ["ObjectStoreWeights", "connect_ray", "learner_batch", "ray_collector"]
