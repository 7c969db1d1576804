"""Export, torch-free deployment and replay on real trained checkpoints, a real onnxruntime session and MuJoCo."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch
from in_process import refusal

from envs.batched.step_env import StepEnv
from envs.mdp.observations import observation_layout
from humam_legged.policy.deploy import OnnxPolicy, rollout
from humam_legged.policy.metadata import export_run, load_run
from humam_legged.rl.config import from_yaml

ROOT = Path(__file__).resolve().parent.parent
DEPLOY_REQUIREMENTS = [  # the README's deploy install: what the torch-free loop imports
    line.strip()
    for line in (ROOT / "requirements-deploy.txt").read_text().splitlines()
    if line.strip() and not line.startswith("#")
]
# default torch init: actions of a useful size, so comparisons are not trivial
TORCH_INIT = {"model.head_init": "torch"}


@pytest.fixture(scope="module", params=["mamba", "mlp"])
def trained(request, tiny_run):
    run_dir = tiny_run(request.param, TORCH_INIT)
    onnx_path = run_dir / "policy.onnx"
    report = export_run(run_dir, onnx_path)
    return request.param, run_dir, onnx_path, report


def test_export_passes_its_check_and_carries_metadata(trained):
    policy, run_dir, onnx_path, report = trained
    assert report["max_abs_err_batch1"] <= 1e-5 and report["max_abs_err_batch1024"] <= 1e-5
    assert report["num_obs"] >= 1000
    assert not list(run_dir.glob("*.onnx.data"))  # one self-contained file
    meta = {p.key: p.value for p in onnx.load(str(onnx_path)).metadata_props}
    assert meta["policy"] == policy and meta["task"] == "jvrc_forward"
    assert json.loads(meta["observation_layout"]) == list(observation_layout().obs_names) and meta["robot"] == "jvrc1"
    assert json.loads(meta["rates"]) == {"control_dt": 0.025, "physics_dt": 0.001}
    assert len(json.loads(meta["pd_gains"])["kp"]) == 12 and "nominal pose" in meta["action"]


def test_export_check_scales_with_the_actions(trained, tmp_path):
    """A policy whose actions reach hundreds of rad (a collapsed one reaches tens) exports: float32 rounding grows
    with the values, so the check allows 1e-5 of each observation's largest action, not 1e-5 absolute."""
    _, run_dir, _, _ = trained
    copy = shutil.copytree(run_dir, tmp_path / "run")
    [checkpoint] = copy.glob("model_*.pt")
    state = torch.load(checkpoint, weights_only=True)
    actor = state["actor_state_dict"]
    last = [k for k, v in actor.items() if k.endswith(".weight") and v.shape[0] == 12][-1]
    actor[last] = actor[last] * 3000.0
    torch.save(state, checkpoint)
    report = export_run(copy, copy / "policy.onnx")
    assert max(report["max_abs_err_batch1"], report["max_abs_err_batch1024"]) > 1e-5  # absolute 1e-5 would refuse
    assert report["max_scaled_err"] <= 1e-5
    _, runner, _ = load_run(copy)  # an independent check on other observations, per observation's scale
    obs = StepEnv(from_yaml(copy / "config.yaml").env, 64, seed=3).get_observations()
    with torch.inference_mode():
        expected = runner.get_inference_policy()(obs).numpy()
    session = ort.InferenceSession(str(copy / "policy.onnx"), providers=["CPUExecutionProvider"])
    got = session.run(None, {"obs": obs["policy"].numpy()})[0]
    scale = np.maximum(1.0, np.abs(expected).max(axis=1, keepdims=True))
    assert np.abs(expected).max() > 10.0 and (np.abs(got - expected) / scale).max() <= 1e-5


def test_onnx_matches_torch_independently_with_a_dynamic_batch(trained):
    _, run_dir, onnx_path, _ = trained
    _, runner, _ = load_run(run_dir)
    actor = runner.get_inference_policy()
    session = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    assert session.get_inputs()[0].name == "obs" and session.get_outputs()[0].name == "actions"
    obs = StepEnv(from_yaml(run_dir / "config.yaml").env, 64, seed=11).get_observations()
    for batch in (1, 7, 64):
        x = obs["policy"][:batch]
        with torch.inference_mode():
            expected = actor(obs[:batch]).numpy()
        got = session.run(None, {"obs": x.numpy()})[0]
        assert got.shape == (batch, 12)
        np.testing.assert_allclose(got, expected, atol=1e-5, rtol=0)
        assert np.abs(expected).max() > 1e-3


def test_deploy_loop_imports_no_torch():
    code = "import sys, humam_legged.policy.deploy; assert 'torch' not in sys.modules, sorted(sys.modules)"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


PLAY_ONNX = ["scripts/play.py", "--onnx", "resources/policies/mamba/policy.onnx", "--steps", "50"]


def test_play_onnx_runs_50_steps_where_torch_cannot_be_imported(tmp_path):
    # None in sys.modules makes every ``import torch`` (and of its submodules' parent) raise ImportError
    code = (
        "import runpy, sys; sys.modules['torch'] = None; sys.argv = sys.argv[1:]; "
        "runpy.run_path(sys.argv[0], run_name='__main__')"
    )
    argv = [sys.executable, "-c", code, *PLAY_ONNX, "--out-dir", str(tmp_path)]
    done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "over 50 steps" in done.stdout and (tmp_path / "trace_0.npz").is_file()


@pytest.mark.slow
def test_play_onnx_runs_in_a_fresh_venv_without_torch(tmp_path):
    """The README's deploy install, in a new venv: numpy, mujoco, onnxruntime, pyyaml, matplotlib and the project
    without its dependencies; torch is absent there, and play.py --onnx walks 50 steps. ``.ci/run`` runs it."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = str(venv / "bin" / "python")
    pip = [python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
    subprocess.run([*pip, *DEPLOY_REQUIREMENTS], check=True, timeout=900)
    subprocess.run([*pip, "--no-deps", "-e", str(ROOT)], check=True, timeout=300)
    assert subprocess.run([python, "-c", "import torch"], capture_output=True).returncode != 0
    done = subprocess.run(
        [python, *PLAY_ONNX, "--out-dir", str(tmp_path / "play")], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert "over 50 steps" in done.stdout


@pytest.mark.parametrize("latency", [0, 13, 30])
def test_deploy_loop_reproduces_the_torch_rollout(trained, latency):
    _, run_dir, onnx_path, _ = trained
    cfg, runner, _ = load_run(run_dir)
    actor = runner.get_inference_policy()
    env_cfg = cfg.env
    env_cfg.domain_rand.enabled = False
    env_cfg.sim.nthread = 1
    env_cfg.sim.action_latency = latency  # physics steps (ms): the same latency in both loops
    env = StepEnv(env_cfg, 1, seed=4)
    plan, phase = env.plans[0].copy(), int(env.phase[0])
    obs, qpos = env.get_observations(), []
    with torch.inference_mode():
        for _ in range(40):
            obs, _, done, _ = env.step(0.1 * actor(obs))  # scaled so the untrained robot stays up longer
            if done[0]:
                break
            qpos.append(env.qpos[0])
    onnx_policy = OnnxPolicy(str(onnx_path))
    deployed = onnx_policy.env().env  # the env the metadata restores, with the same latency
    deployed.sim.action_latency = latency
    trace = rollout(
        lambda o: 0.1 * onnx_policy(o), plan, env=deployed, phase=phase, steps=len(qpos), plan_in_world=True
    )
    n = min(len(qpos), len(trace.qpos))
    assert n >= 10
    np.testing.assert_allclose(trace.qpos[:n], np.array(qpos)[:n], atol=1e-4)
    if latency:  # and it tells latencies apart: without the latency, the deploy loop leaves that tolerance
        prompt = rollout(lambda o: 0.1 * onnx_policy(o), plan, phase=phase, steps=n, plan_in_world=True)
        assert np.abs(prompt.qpos - np.array(qpos)[: len(prompt.qpos)]).max() > 2e-4


def play(*args):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "play.py"), *args], capture_output=True, text=True)


def test_play_writes_video_trace_and_plots(trained, tmp_path):
    _, run_dir, onnx_path, _ = trained
    video = tmp_path / "walk.mp4"  # a bare file name goes beside the traces, not into the working directory
    result = play("--load-run", str(run_dir), "--steps", "12", "--video", "walk.mp4", "--out-dir", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert "episode 0" in result.stdout and "targets reached" in result.stdout
    import imageio.v2 as imageio

    reader = imageio.get_reader(str(video))
    frames = np.array([reader.get_data(i) for i in range(reader.count_frames())])
    assert len(frames) >= 2 and frames.std() > 5.0 and np.abs(frames[-1].astype(float) - frames[0]).mean() > 0.01
    trace = np.load(tmp_path / "trace_0.npz")
    assert {"time", "qpos", "qvel", "torque", "sole", "grf", "targets", "terms", "reward"} <= set(trace.files)
    assert trace["torque"].shape[1] == 12 and trace["terms"].shape[1] == 6
    for png in ("foot_trajectory.png", "joint_torques.png"):
        assert (tmp_path / png).stat().st_size > 10_000
    # the exported file replays through the torch-free loop
    result = play("--onnx", str(onnx_path), "--steps", "12", "--out-dir", str(tmp_path / "onnx"))
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "onnx" / "trace_0.npz").is_file()


def test_bad_checkpoint_and_policy_mismatch_give_clear_errors(trained, tiny_run, tmp_path):
    policy, run_dir, _, _ = trained
    result = play("--load-run", str(run_dir), "--checkpoint", "999", "--steps", "2")
    assert result.returncode == 2 and "checkpoint '999' not found" in result.stderr
    result = play("--onnx", str(tmp_path / "missing.onnx"))
    assert result.returncode == 2 and "ONNX file not found" in result.stderr
    other = "mlp" if policy == "mamba" else "mamba"
    other_dir = tiny_run(other, TORCH_INIT)
    mixed = tmp_path / "mixed"
    shutil.copytree(run_dir, mixed)
    shutil.copy(other_dir / "model_0.pt", mixed / "model_7.pt")
    result = play("--load-run", str(mixed), "--checkpoint", "7", "--steps", "2")
    assert result.returncode == 2 and "does not match this policy" in result.stderr


@pytest.mark.parametrize("name", ["mamba", "mlp"])
def test_shipped_policy_replays_without_training(name, tmp_path):
    shipped = ROOT / "resources" / "policies" / name
    assert (shipped / "policy.onnx").is_file() and (shipped / "summary.md").is_file()
    result = play("--task", "jvrc_forward", "--pretrained", name, "--steps", "80", "--out-dir", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert "episode 0 [forward]" in result.stdout and "no fall" in result.stdout
    # the shipped ONNX file is the shipped checkpoint
    meta = {p.key: p.value for p in onnx.load(str(shipped / "policy.onnx")).metadata_props}
    assert meta["policy"] == name and (shipped / f"model_{meta['checkpoint_iteration']}.pt").is_file()
    bad = play("--pretrained", "transformer")
    assert bad.returncode == 2 and "unknown shipped policy 'transformer'" in bad.stderr and "mamba" in bad.stderr


def test_ship_policy_writes_checkpoint_onnx_and_summary(trained, tmp_path):
    policy, run_dir, _, _ = trained
    script = [sys.executable, str(ROOT / "scripts" / "ship_policy.py"), str(run_dir), "--name", policy]
    result = subprocess.run([*script, "--dest", str(tmp_path), "--steps", "50"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    out = tmp_path / policy
    assert {"config.yaml", "model_0.pt", "policy.onnx", "summary.md"} <= {p.name for p in out.iterdir()}
    summary = (out / "summary.md").read_text()
    assert "| jvrc_curved |" in summary and "ONNX check: max error" in summary


def test_play_warns_on_an_untrained_task_and_writes_one_folder_per_task(trained):
    _, run_dir, _, _ = trained  # trained on jvrc_forward only
    result = play("--load-run", str(run_dir), "--task", "jvrc_curved", "--steps", "3")
    assert result.returncode == 0, result.stderr
    assert "warning: the policy was not trained on curved walking (trained on: forward)" in result.stderr
    assert (run_dir / "play" / "jvrc_curved" / "trace_0.npz").is_file()
    quiet = play("--load-run", str(run_dir), "--steps", "3")
    assert quiet.returncode == 0 and "warning" not in quiet.stderr
    assert (run_dir / "play" / "jvrc_forward" / "trace_0.npz").is_file()


def test_evaluation_labels_a_shipped_policy_by_its_folder(tmp_path):
    onnx_path = ROOT / "resources" / "policies" / "mamba" / "policy.onnx"
    script = [sys.executable, str(ROOT / "scripts" / "evaluate.py"), str(onnx_path), "--tasks", "jvrc_standing"]
    result = subprocess.run(
        [*script, "--steps", "20", "--num-envs", "1", "--output", str(tmp_path)], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    assert "evaluating mamba (" in result.stdout
    assert "mamba,mamba,jvrc_standing," in (tmp_path / "success.csv").read_text()


def test_play_names_a_missing_checkpoint_file_and_an_absent_log_folder(tmp_path, capsys):
    missing = tmp_path / "no" / "such" / "model_5.pt"
    assert f"checkpoint {missing}: no such file" in refusal("play", ["--checkpoint", missing], capsys)
    logs = tmp_path / "logs"
    stderr = refusal("play", ["--task", "jvrc_forward", "--log-dir", logs], capsys)
    assert f"no runs: {logs / 'jvrc_forward'}" in stderr and "does not exist" in stderr


@pytest.mark.skipif(bool(os.environ.get("DISPLAY")), reason="glfw renders where there is a display")
def test_play_with_a_mujoco_gl_that_cannot_render_fails_in_one_line_naming_egl_and_osmesa(tmp_path):
    env = {**os.environ, "MUJOCO_GL": "glfw"}
    env.pop("DISPLAY", None)
    argv = [sys.executable, "scripts/play.py", "--onnx", "resources/policies/mamba/policy.onnx", "--steps", "5"]
    done = subprocess.run(
        [*argv, "--video", "walk.mp4", "--out-dir", str(tmp_path)], cwd=ROOT, env=env, capture_output=True, text=True
    )
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith("play.py: error: MUJOCO_GL=glfw cannot render here") and "MUJOCO_GL=egl" in lines[0]
    assert "osmesa" in lines[0]
