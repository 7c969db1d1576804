"""Damaged, truncated, mismatched or foreign policy files: each command says in one line what is wrong (exit 2)."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch
import yaml
from in_process import completed, refusal
from onnx import TensorProto, helper, numpy_helper

ROOT = Path(__file__).resolve().parent.parent
MLP = ROOT / "resources" / "policies" / "mlp"
MLP_CHECKPOINT = next(MLP.glob("model_*.pt"))  # the one checkpoint of the shipped baseline
MAMBA = ROOT / "resources" / "policies" / "mamba"


def refused(script: str, args: list, capsys: pytest.CaptureFixture, *needles: str) -> str:
    """``scripts/<script>`` in this process refused ``args``: exit 2, one stderr line holding every needle."""
    line = refusal(script.removesuffix(".py"), args, capsys).strip()
    assert all(n in line for n in needles), line
    return line


def make_run(tmp_path: Path, source: Path = MLP, **changes) -> Path:
    """A run directory with ``source``'s config, made cheap to load (1 env, no compile), and no checkpoint yet."""
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    cfg = yaml.safe_load((source / "config.yaml").read_text())
    cfg["runner"].update(num_envs=1, torch_compile_mode="none", num_ranks=1)
    for key, value in changes.items():
        cfg[key] = value
    (run_dir / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    return run_dir


def mlp_checkpoint() -> dict:
    return torch.load(MLP_CHECKPOINT, weights_only=True, map_location="cpu")


CHECKPOINTS = {
    "corrupted": (lambda path: path.write_bytes(b"\x8fnot a checkpoint at all"), "is damaged or not a checkpoint"),
    "truncated": (
        lambda path: path.write_bytes((MLP_CHECKPOINT).read_bytes()[:4096]),
        "is damaged or not a checkpoint",
    ),
    "not_rsl_rl": (lambda path: torch.save({"weights": torch.zeros(2)}, path), "not an rsl-rl checkpoint"),
    "wrong_shape": (
        lambda path: torch.save(
            {
                **(c := mlp_checkpoint()),
                "actor_state_dict": {**c["actor_state_dict"], "mlp.0.weight": torch.zeros(256, 40)},
            },
            path,
        ),
        "mlp.0.weight is (256, 40) in the file but (256, 39) here",
    ),
}


@pytest.mark.parametrize("case", sorted(CHECKPOINTS))
def test_play_names_a_bad_checkpoint(case, tmp_path, capsys):
    write, message = CHECKPOINTS[case]
    run_dir = make_run(tmp_path)
    write(run_dir / "model_1.pt")
    args = ["--load-run", run_dir, "--steps", "2", "--out-dir", tmp_path / "play"]
    refused("play.py", args, capsys, str(run_dir / "model_1.pt"), message)


def test_play_names_a_checkpoint_of_another_policy(tmp_path, capsys):
    run_dir = make_run(tmp_path, MAMBA)
    shutil.copy(MLP_CHECKPOINT, run_dir / MLP_CHECKPOINT.name)
    needles = MLP_CHECKPOINT.name, "does not match this policy/config (actor:", "tensor(s) of this model missing"
    refused("play.py", ["--load-run", run_dir, "--steps", "2"], capsys, *needles)


@pytest.mark.parametrize("script", ["export_onnx.py", "evaluate.py", "ship_policy.py", "train.py"])
def test_every_command_names_a_damaged_checkpoint(script, tmp_path, capsys):
    run_dir = make_run(tmp_path)
    (run_dir / "model_1.pt").write_bytes(b"PK\x03\x04 truncated")
    args = {
        "export_onnx.py": ["--load-run", run_dir, "--output", tmp_path / "p.onnx"],
        "evaluate.py": [run_dir, "--tasks", "jvrc_standing", "--steps", "2", "--output", tmp_path / "eval"],
        "ship_policy.py": [run_dir, "--name", "x", "--dest", tmp_path / "dest"],
        "train.py": ["--task", "jvrc_mixed", "--policy", "mlp", "--resume", "--load-run", run_dir, "--ranks", "1"],
    }[script]
    refused(script, args, capsys, str(run_dir / "model_1.pt"), "is damaged or not a checkpoint")


class _Payload:
    """Unpickling this calls ``os.system``: what a crafted checkpoint would hide in its ``infos``."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def crafted_run(tmp_path: Path) -> tuple[Path, Path]:
    """A run directory whose checkpoint is the shipped MLP's with a payload in ``infos``, and the payload's marker."""
    run_dir, marker = make_run(tmp_path), tmp_path / "marker"
    torch.save({**mlp_checkpoint(), "infos": {"note": _Payload(marker)}}, run_dir / MLP_CHECKPOINT.name)
    return run_dir, marker


CRAFTED_ARGS = {
    "play.py": lambda run_dir, tmp: ["--load-run", run_dir, "--steps", "2", "--out-dir", tmp / "play"],
    "train.py": lambda run_dir, tmp: ["--task", "jvrc_mixed", "--policy", "mlp", "--resume", "--load-run", run_dir],
    "train.py --init-from": lambda run_dir, tmp: [
        "--task",
        "jvrc_mixed",
        "--policy",
        "mlp",
        "--init-from",
        run_dir / MLP_CHECKPOINT.name,
        "--log-dir",
        tmp / "logs",
    ],
    "export_onnx.py": lambda run_dir, tmp: ["--load-run", run_dir, "--output", tmp / "p.onnx"],
    "evaluate.py": lambda run_dir, tmp: [run_dir, "--tasks", "jvrc_standing", "--steps", "2", "--output", tmp / "e"],
    "ship_policy.py": lambda run_dir, tmp: [run_dir, "--name", "x", "--dest", tmp / "dest"],
}


@pytest.mark.parametrize("script", sorted(CRAFTED_ARGS))
def test_a_crafted_checkpoint_runs_nothing(script, tmp_path, capsys):
    run_dir, marker = crafted_run(tmp_path)
    line = refused(
        script.split()[0],
        CRAFTED_ARGS[script](run_dir, tmp_path),
        capsys,
        str(run_dir / MLP_CHECKPOINT.name),
        "contains objects that are not weights (",
        "posix.system",
        "refused",
        "--trust-checkpoint",
    )
    assert not marker.exists(), line


def test_the_payload_is_real_and_trust_checkpoint_runs_it(tmp_path, capsys):
    run_dir, marker = crafted_run(tmp_path)
    args = ["--load-run", run_dir, "--steps", "2", "--out-dir", tmp_path / "play", "--trust-checkpoint"]
    completed("play", args, capsys)
    assert marker.exists()  # so the refusals above are the safe loader's doing, not a dud payload


def test_a_trusted_checkpoint_ships_as_its_weights_alone(tmp_path, capsys):
    run_dir, marker = crafted_run(tmp_path)
    dest = tmp_path / "dest"
    completed("ship_policy", [run_dir, "--name", "x", "--dest", dest, "--steps", "50", "--trust-checkpoint"], capsys)
    shipped = torch.load(dest / "x" / MLP_CHECKPOINT.name, weights_only=True)
    original = mlp_checkpoint()
    assert shipped["infos"] is None and shipped["iter"] == original["iter"]
    assert all(torch.equal(shipped["actor_state_dict"][k], v) for k, v in original["actor_state_dict"].items())


CONFIGS = {
    "unknown_key": (lambda cfg: cfg["model"].update(attention_heads=4), "unknown config key 'model.attention_heads'"),
    "missing_key": (lambda cfg: cfg.pop("env"), "missing key(s) env"),
    "bad_value": (lambda cfg: cfg["model"].update(head_init="xavier"), "unknown head_init 'xavier'"),
    "section_not_a_mapping": (lambda cfg: cfg.update(runner="x"), "config key 'runner' is a section of keys"),
    "model_not_a_mapping": (lambda cfg: cfg.update(model=None), "config key 'model' is a section of keys"),
    "unknown_backend": (lambda cfg: cfg["runner"].update(logger="wandb"), "unknown runner.logger 'wandb'"),
}


@pytest.mark.parametrize("case", sorted(CONFIGS))
@pytest.mark.parametrize("script", ["play.py", "train.py"])
def test_a_config_of_another_version_is_named(case, script, tmp_path, capsys):
    change, message = CONFIGS[case]
    run_dir = make_run(tmp_path)
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
    change(cfg)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    shutil.copy(MLP_CHECKPOINT, run_dir / MLP_CHECKPOINT.name)
    args = ["--load-run", run_dir, "--steps", "2"] if script == "play.py" else []
    if script == "train.py":
        args = ["--task", "jvrc_mixed", "--policy", "mlp", "--resume", "--load-run", run_dir, "--ranks", "1"]
    refused(script, args, capsys, str(run_dir / "config.yaml"), message)


def test_a_config_that_is_not_yaml_is_named(tmp_path, capsys):
    run_dir = make_run(tmp_path)
    (run_dir / "config.yaml").write_text("task: [jvrc_forward\n")
    shutil.copy(MLP_CHECKPOINT, run_dir / MLP_CHECKPOINT.name)
    refused("play.py", ["--load-run", run_dir], capsys, str(run_dir / "config.yaml"), "not a readable run config")


def tiny_onnx(path: Path, obs_dim: int = 39, metadata: dict[str, str] | None = None) -> Path:
    """A linear policy (batch, obs_dim) -> (batch, 12) with the given metadata."""
    weight = numpy_helper.from_array(np.zeros((obs_dim, 12), dtype=np.float32), "w")
    graph = helper.make_graph(
        [helper.make_node("MatMul", ["obs", "w"], ["actions"])],
        "policy",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", obs_dim])],
        [helper.make_tensor_value_info("actions", TensorProto.FLOAT, ["batch", 12])],
        [weight],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 18)])
    model.ir_version = 8
    for key, value in (metadata or {}).items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(model, str(path))
    return path


ONNX_FILES = {
    "corrupted": (lambda p: p.write_bytes(b"\x08\x07garbage"), "is damaged or not an ONNX model"),
    "truncated": (
        lambda p: p.write_bytes((MLP / "policy.onnx").read_bytes()[:2048]),
        "is damaged or not an ONNX model",
    ),
    "wrong_shape": (lambda p: tiny_onnx(p, obs_dim=48), "not a jvrc1 policy"),
    "bad_metadata": (
        lambda p: tiny_onnx(p, metadata={"task": "jvrc_forward", "env_config": "{not json"}),
        "policy metadata this version cannot read",
    ),
}


@pytest.mark.parametrize("case", sorted(ONNX_FILES))
@pytest.mark.parametrize("script", ["play.py", "evaluate.py"])
def test_a_bad_onnx_file_is_named(case, script, tmp_path, capsys):
    write, message = ONNX_FILES[case]
    path = tmp_path / "policy.onnx"
    write(path)
    if script == "play.py":
        args = ["--onnx", path, "--steps", "2", "--out-dir", tmp_path / "play"]
    else:
        args = [path, "--tasks", "jvrc_standing", "--steps", "2", "--output", tmp_path / "eval"]
    refused(script, args, capsys, str(path), message)


def test_every_reader_restores_the_same_env_from_one_file(tmp_path):
    """play (ONNX and checkpoint), evaluation and deploy turn the same metadata into the same env config."""
    from envs.config import EnvConfig
    from humam_legged.evaluation.evaluate import OnnxActor, task_config
    from humam_legged.policy.deploy import OnnxPolicy
    from humam_legged.policy.metadata import onnx_metadata, policy_env
    from humam_legged.rl.config import from_yaml

    cfg = from_yaml(MAMBA / "config.yaml")
    metadata = onnx_metadata(cfg, MAMBA, 3305)
    path = tiny_onnx(tmp_path / "policy.onnx", metadata=metadata)
    stored = {p.key: p.value for p in onnx.load(str(MAMBA / "policy.onnx")).metadata_props}
    # what export_run wrote, read by today's code (a field added since takes its default in both)
    assert EnvConfig.from_dict(json.loads(stored["env_config"])) == EnvConfig.from_dict(
        json.loads(metadata["env_config"])
    )
    for task in ("jvrc_forward", "jvrc_mixed"):
        expected = policy_env(metadata, task).env
        assert OnnxPolicy(str(path)).env(task).env == expected  # play --onnx, deploy
        assert task_config(task, OnnxActor(path), domain_rand=expected.domain_rand.enabled) == expected  # evaluate
        assert policy_env(metadata, task, source="run").env == expected  # play --load-run
        assert expected.sim == cfg.env.sim and expected.rewards == cfg.env.rewards
    assert policy_env(metadata).task == "jvrc_mixed" and policy_env(metadata).trained_modes == {
        m: w for m, w in cfg.env.modes.items()
    }


def test_a_resume_checks_the_values_it_overrides(tmp_path, capsys):
    run_dir = make_run(tmp_path)
    shutil.copy(MLP_CHECKPOINT, run_dir / MLP_CHECKPOINT.name)
    args = ["--task", "jvrc_mixed", "--policy", "mlp", "--resume", "--load-run", run_dir, "--ranks", "1"]
    refused("train.py", [*args, "--set", "algorithm.schedule=bogus"], capsys, "unknown algorithm.schedule 'bogus'")


def test_play_loads_a_checkpoint_path_and_writes_one_replay_beside_it(tmp_path, capsys, monkeypatch):
    run_dir = make_run(tmp_path)
    checkpoint = run_dir / MLP_CHECKPOINT.name
    shutil.copy(MLP_CHECKPOINT, checkpoint)
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    monkeypatch.chdir(cwd)  # no logs/ here, as a new user runs it
    first = completed("play", ["--steps", "2", "--checkpoint", checkpoint, "--episodes", "3"], capsys)
    assert f"policy: {checkpoint} (mlp)" in first
    out = run_dir / "play" / "jvrc_mixed"  # the run's own task
    assert sorted(p.name for p in out.glob("trace_*.npz")) == ["trace_0.npz", "trace_1.npz", "trace_2.npz"]
    # a second, shorter replay leaves only its own files: no trace of the first one's episodes 1 and 2
    second = completed("play", ["--steps", "2", "--checkpoint", checkpoint, "--episodes", "1"], capsys)
    assert f"removed 5 files of an older replay from {out}" in second
    assert sorted(p.name for p in out.iterdir()) == ["foot_trajectory.png", "joint_torques.png", "trace_0.npz"]
    # an iteration still selects within the run
    iteration = MLP_CHECKPOINT.stem.removeprefix("model_")
    within = completed("play", ["--steps", "2", "--load-run", run_dir, "--checkpoint", iteration], capsys)
    assert f"policy: {checkpoint} (mlp)" in within
    loose = shutil.copy(MLP_CHECKPOINT, cwd / "other.pt")
    refused("play.py", ["--checkpoint", "other.pt"], capsys, "other.pt", "no config.yaml beside it", "--load-run")
    assert not (cwd / "play").exists() and Path(loose).is_file()


@pytest.mark.parametrize(
    "source",
    [["--pretrained", "mlp"], ["--onnx", MLP / "policy.onnx"], ["--checkpoint", MLP_CHECKPOINT]],
    ids=["pretrained", "onnx", "checkpoint"],
)
def test_a_shipped_policy_replays_into_the_working_directory_not_into_resources(source, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    completed("play", ["--steps", "2", *source], capsys)
    assert list((tmp_path / "play" / "pretrained_mlp").glob("jvrc_*/trace_0.npz"))
    assert not (MLP / "play").exists()


def test_init_from_names_a_missing_file_a_clash_with_resume_and_another_policy(tmp_path, capsys):
    args = ["--task", "jvrc_mixed", "--policy", "mlp", "--log-dir", str(tmp_path / "logs")]
    missing = tmp_path / "none.pt"
    for extra, message in (
        (["--init-from", str(missing)], f"checkpoint not found: {missing}"),
        (["--init-from", str(MLP_CHECKPOINT), "--resume"], "--init-from starts a new run; --resume continues one"),
    ):  # in this process: both are refused before any env exists
        assert message in refusal("train", [*args, *extra], capsys)
    other = [*args[:3], "mamba", *args[4:], "--init-from", MLP_CHECKPOINT, "--ranks", "1"]
    refused("train.py", other, capsys, str(MLP_CHECKPOINT), "does not match this policy/config")
    assert not (tmp_path / "logs").exists() or not list((tmp_path / "logs").rglob("model_*.pt"))
