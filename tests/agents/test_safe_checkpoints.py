"""A PPO checkpoint someone shares cannot run code here: a crafted pickle inside one is refused
by ``evaluate.py``, ``train.py --init`` and ``train.py --resume`` before anything runs or is
written, while every shipped checkpoint loads by the same safe path. ``BAD_CHECKPOINTS`` is
counted in docs/reliability.md's table."""

from __future__ import annotations

import argparse
import base64
import io
import json
import os
import pickle
import shutil
import zipfile
from pathlib import Path

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.save_util import load_from_zip_file

import evaluate
import train
from objnav_env.agents.ppo.checkpoint import read_checkpoint, verify_checkpoint
from objnav_env.agents.ppo.policy import CHECKPOINT_DIR, PPOPolicy, load_ppo, shipped_checkpoints
from objnav_env.core.limits import CHECKPOINT_MB, UnsafeInputError

ROOT = Path(__file__).resolve().parents[2]
#: The smallest shipped checkpoint (weights only): the template the crafted files start from.
TEMPLATE = "ppo_belief"
SHIPPED = [
    *(CHECKPOINT_DIR / f"{name}.zip" for name in shipped_checkpoints()),
    *sorted((ROOT / "training_runs").glob("*/latest.zip")),
]


class _Call:
    """Pickles as ``function(*args)``: what a crafted pickle makes the loader call."""

    def __init__(self, function, *args):
        self.function, self.args = function, args

    def __reduce__(self):
        return self.function, self.args


def _writes(marker: Path) -> str:
    return f"open({str(marker)!r}, 'w').write('ran')"


#: (case, data entry replaced, pickle builder taking the marker file, what the refusal says).
#: Each pickle would write the marker, or set a class attribute, if it were run.
BAD_CHECKPOINTS = (
    (
        "exec in the observation space",
        "observation_space",
        lambda marker: pickle.dumps(_Call(exec, _writes(marker))),
        "refers to builtins.exec",
    ),
    (
        "os.system in the policy class",
        "policy_class",
        lambda marker: pickle.dumps(_Call(os.system, f"touch {marker}")),
        "refers to posix.system",
    ),
    (
        "eval in the learning-rate schedule",
        "lr_schedule",
        lambda marker: pickle.dumps(_Call(eval, _writes(marker))),
        "refers to builtins.eval",
    ),
    (
        "cloudpickled lambda (code object) in the clip range",
        "clip_range",
        lambda marker: cloudpickle.dumps(lambda _: open(marker, "w").write("ran")),  # noqa: SIM115
        "refers to cloudpickle",
    ),
    (
        "an unknown entry holding exec",
        "innocent_looking",
        lambda marker: pickle.dumps(_Call(exec, _writes(marker))),
        "refers to builtins.exec",
    ),
    (
        "an allowed class called with the file's arguments",
        "action_space",
        lambda marker: pickle.dumps(_Call(gym.spaces.Box, 0.0, 1.0, (2,))),
        "calls Box",
    ),
    (
        "attributes set on an allowed class",
        "clip_range",
        lambda marker: (
            b"\x80\x04cstable_baselines3.common.utils\nFloatSchedule\nN}\x8c\x01xK\x01s\x86b."
        ),
        "sets attributes of FloatSchedule",
    ),
    (
        "protocol-0 INST opcode",
        "observation_space",
        lambda marker: b"(S'f4'\ninumpy\ndtype\n.",
        "INST opcode",
    ),
    (
        "a data type as the policy class",
        "policy_class",
        lambda marker: pickle.dumps(np.dtype),
        "not an SB3 policy class",
    ),
)
_CASE_IDS = [case[0] for case in BAD_CHECKPOINTS]


def craft(target: Path, entry: str, payload: bytes) -> Path:
    """A copy of the template checkpoint (and its settings JSON) with ``data[entry]`` replaced
    by the pickle ``payload``, as SB3 stores one."""
    source = CHECKPOINT_DIR / f"{TEMPLATE}.zip"
    with zipfile.ZipFile(source) as original, zipfile.ZipFile(target, "w") as crafted:
        for member in original.infolist():
            content = original.read(member)
            if member.filename == "data":
                data = json.loads(content)
                data[entry] = {
                    ":type:": "<class 'x'>",
                    ":serialized:": base64.b64encode(payload).decode(),
                }
                content = json.dumps(data).encode()
            crafted.writestr(member, content)
    shutil.copy(source.with_suffix(".json"), target.with_suffix(".json"))
    return target


@pytest.fixture
def marker(tmp_path):
    return tmp_path / "marker"


@pytest.mark.parametrize("case", BAD_CHECKPOINTS, ids=_CASE_IDS)
def test_a_crafted_pickle_is_refused_without_running(case, marker, tmp_path):
    name, entry, build, message = case
    crafted = craft(tmp_path / "crafted.zip", entry, build(marker))
    with pytest.raises(UnsafeInputError, match=message) as refusal:
        load_ppo(crafted, device="cpu")
    assert str(crafted) in str(refusal.value) and "\n" not in str(refusal.value)
    assert not marker.exists()


@pytest.mark.parametrize("entry", ["observation_space", "policy_class"])
def test_the_crafted_pickles_do_run_through_sb3s_own_loader(entry, marker, tmp_path):
    """The payloads are real: SB3's ``load_from_zip_file`` (what ``PPO.load`` calls) runs them."""
    crafted = craft(tmp_path / "crafted.zip", entry, pickle.dumps(_Call(exec, _writes(marker))))
    load_from_zip_file(crafted, device="cpu")
    assert marker.read_text() == "ran"


def _one_line_refusal(capsys) -> str:
    err = capsys.readouterr().err
    line = err.strip().splitlines()[-1]
    assert "Traceback" not in err
    return line


def test_evaluate_refuses_a_crafted_checkpoint_before_writing(marker, tmp_path, capsys):
    crafted = craft(
        tmp_path / "crafted.zip", "observation_space", pickle.dumps(_Call(exec, _writes(marker)))
    )
    out = tmp_path / "results" / "x.json"
    with pytest.raises(SystemExit) as stop:
        evaluate.main(
            f"--policy ppo --checkpoint {crafted} --episodes 1 --max-steps 5 --no-progress --out {out}".split()
        )
    assert stop.value.code == 2
    line = _one_line_refusal(capsys)
    assert str(crafted) in line and "builtins.exec" in line
    assert not marker.exists()
    assert not out.parent.exists() or not any(out.parent.iterdir())


@pytest.mark.parametrize("flag", ["--init", "--resume"])
def test_train_refuses_a_crafted_checkpoint_before_starting(flag, marker, tmp_path, capsys):
    crafted = craft(
        tmp_path / "crafted.zip", "lr_schedule", pickle.dumps(_Call(exec, _writes(marker)))
    )
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as stop:
        train.main(["--out", str(out), flag, str(crafted), "--total-steps", "64", "--no-progress"])
    assert stop.value.code == 2
    line = _one_line_refusal(capsys)
    assert f"error: {flag}: {crafted} (data.lr_schedule)" in line and "builtins.exec" in line
    assert not marker.exists()
    assert not out.exists()


def test_a_checkpoint_over_the_size_cap_is_refused_naming_the_override(tmp_path, monkeypatch):
    """A member declaring 2 MiB (zeros, a few KiB compressed) against a 1 MiB cap: refused
    from the zip's directory, before anything is decompressed."""
    source = CHECKPOINT_DIR / f"{TEMPLATE}.zip"
    bomb = tmp_path / "bomb.zip"
    shutil.copy(source, bomb)
    with zipfile.ZipFile(bomb, "a", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("padding.bin", bytes(2 << 20))
    monkeypatch.setenv(CHECKPOINT_MB.env_var, "2")
    with pytest.raises(
        UnsafeInputError, match=r"members' decompressed size is 3\.\d MiB, over 2 MiB"
    ) as refusal:
        load_ppo(bomb, device="cpu")
    assert f"{CHECKPOINT_MB.env_var}=2; set it higher" in str(refusal.value)
    monkeypatch.setenv(CHECKPOINT_MB.env_var, "4")
    assert load_ppo(bomb, device="cpu").policy is not None  # the override lets it through


def test_a_bad_override_is_named(monkeypatch):
    monkeypatch.setenv(CHECKPOINT_MB.env_var, "lots")
    with pytest.raises(ValueError, match="OBJNAV_MAX_CHECKPOINT_MB must be a positive integer"):
        read_checkpoint(CHECKPOINT_DIR / f"{TEMPLATE}.zip")


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(ROOT)) for p in SHIPPED])
def test_every_shipped_checkpoint_loads_safely_to_what_sb3_loads(path, monkeypatch):
    """The safe path gives SB3's own load, weight for weight, space for space, and the
    action space's generator state too; SB3 unpickles nothing on the way."""
    from objnav_env.agents.ppo.direction import DirectionPPO
    from objnav_env.agents.ppo.policy import _policy_kwargs

    data = read_checkpoint(path).data
    model_class = DirectionPPO if "DirectionPolicy" in json.dumps(data["policy_class"]) else PPO
    reference = model_class.load(
        path, device="cpu", custom_objects={"policy_kwargs": _policy_kwargs(data)}
    )

    def refuse(*args, **kwargs):
        raise AssertionError("SB3 unpickled something")

    monkeypatch.setattr("stable_baselines3.common.save_util.cloudpickle.loads", refuse)
    model = load_ppo(path, device="cpu")
    assert type(model) is type(reference) and type(model.policy) is type(reference.policy)
    ours, theirs = model.policy.state_dict(), reference.policy.state_dict()
    assert ours.keys() == theirs.keys()
    assert all(torch.equal(ours[key], theirs[key]) for key in ours)
    assert model.observation_space == reference.observation_space
    assert model.action_space == reference.action_space
    state = model.action_space.np_random.bit_generator.state
    assert state == reference.action_space.np_random.bit_generator.state
    assert model.num_timesteps == reference.num_timesteps
    assert verify_checkpoint(path).path == path


def test_the_archive_is_read_once(tmp_path):
    """SB3 loads the bytes that were checked: replacing the file after the read changes nothing."""
    path = tmp_path / "x.zip"
    shutil.copy(CHECKPOINT_DIR / f"{TEMPLATE}.zip", path)
    checkpoint = read_checkpoint(path)
    path.write_bytes(b"not a zip any more")
    with zipfile.ZipFile(io.BytesIO(checkpoint.raw)) as archive:
        assert "data" in archive.namelist()


def test_an_array_the_pickle_sizes_itself_is_refused_before_it_is_allocated(tmp_path):
    """numpy's own pickles rebuild an empty array and fill it from their bytes; one asking
    ``_reconstruct`` for 1.4 G elements up front is refused (it would allocate them)."""
    bomb = b"\x80\x02cnumpy.core.multiarray\n_reconstruct\ncnumpy\nndarray\nJ\x00\xe4\x0bT\x85C\x01b\x87R."
    crafted = craft(tmp_path / "crafted.zip", "_last_obs", bomb)
    with pytest.raises(
        ValueError, match=r"data\._last_obs\): not a readable pickle .*ndarray\(1410065408,\)"
    ):
        load_ppo(crafted, device="cpu")
    arrays = [np.arange(6, dtype=np.float32).reshape(2, 3)]
    for protocol in (2, 4, 5):  # what numpy 1 and 2 pickles look like, each loads
        crafted = craft(
            tmp_path / f"p{protocol}.zip", "_last_obs", pickle.dumps(arrays, protocol=protocol)
        )
        assert load_ppo(crafted, device="cpu")._last_obs[0].tolist() == arrays[0].tolist()


def test_a_refusal_names_the_flag_that_trusts_the_file_and_the_flag_loads_it(
    marker, tmp_path, monkeypatch
):
    """``--trust-checkpoint`` (OBJNAV_TRUST_CHECKPOINTS=1) hands the file to SB3's unpickler,
    which runs its payload: the refusal says so, and the flag does it."""
    from objnav_env.core.limits import TRUST_CHECKPOINTS
    from objnav_env.pipelines._trust import add_trust_option, apply_trust

    crafted = craft(
        tmp_path / "crafted.zip", "observation_space", pickle.dumps(_Call(exec, _writes(marker)))
    )
    with pytest.raises(UnsafeInputError, match="--trust-checkpoint") as refusal:
        PPOPolicy.check_checkpoint(crafted)
    assert f"{TRUST_CHECKPOINTS}=1" in str(refusal.value) and not marker.exists()
    monkeypatch.setenv(TRUST_CHECKPOINTS, "0")  # restored (unset) after the test
    parser = argparse.ArgumentParser()
    add_trust_option(parser)
    apply_trust(parser.parse_args(["--trust-checkpoint"]))
    PPOPolicy.check_checkpoint(crafted)  # only the size cap now
    with pytest.raises(Exception):  # noqa: B017 - the payload replaced the space: SB3 fails after
        load_ppo(crafted, device="cpu")
    assert marker.read_text() == "ran"
