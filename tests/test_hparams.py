"""TensorBoard's HParams dashboard: every finished run is one entry (its keys and final metrics),
and a resumed run is still one entry, with the resumed run's metrics."""

import pytest
from conftest import TINY, read_summary, run_cli
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from tensorboard.plugins.hparams import plugin_data_pb2

pytestmark = pytest.mark.slow


def _hparams(run_dir):
    directory = run_dir / "tb" / "hparams"
    accumulator = EventAccumulator(str(directory), size_guidance={"scalars": 0})
    accumulator.Reload()
    content = accumulator.PluginTagToContent("hparams")
    start = plugin_data_pb2.HParamsPluginData.FromString(content["_hparams_/session_start_info"]).session_start_info
    metrics = {tag: [(e.step, e.value) for e in accumulator.Scalars(tag)] for tag in accumulator.Tags()["scalars"]}
    return len(list(directory.iterdir())), start.hparams, metrics


def test_a_run_and_its_resume_are_one_hparams_entry_with_the_final_metrics(tmp_path):
    run_dir = tmp_path / "run"
    first = run_cli("deeprl.train", "algo=dqn", "seed=3", f"hydra.run.dir={run_dir}", *TINY)
    assert first.returncode == 0, first.stderr
    files, keys, metrics = _hparams(run_dir)
    assert files == 1
    assert keys["seed"].number_value == 3 and keys["algo.name"].string_value == "dqn"
    assert keys["network.hidden_sizes"].string_value == "[128, 128]"  # a list, as text (configs/tuned/dqn-cartpole.yaml)
    assert metrics["hparams/frames"] == [(512, 512.0)]

    resumed = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert resumed.returncode == 0, resumed.stderr
    files, keys, metrics = _hparams(run_dir)
    summary = read_summary(run_dir)
    assert files == 1  # written anew, not a second session beside the first
    assert metrics["hparams/frames"] == [(768, 768.0)]
    assert abs(metrics["hparams/eval_return_mean"][0][1] - summary["eval_return_mean"]) < 1e-3
    assert keys["total_frames"].number_value == 768
