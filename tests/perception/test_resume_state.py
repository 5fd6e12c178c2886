"""``train_perception``'s resumable checkpoint loads with torch's ``weights_only`` unpickler:
what the trainer saves comes back (the generator mid-stream included), and a crafted one that
would run code is refused without running it."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from objnav_env.pipelines.train_perception import _load_resume_state


class _Call:
    def __init__(self, function, *args):
        self.function, self.args = function, args

    def __reduce__(self):
        return self.function, self.args


def test_the_saved_state_comes_back(tmp_path):
    model = torch.nn.Linear(3, 2)
    optimizer = torch.optim.Adam(model.parameters())
    model(torch.ones(1, 3)).sum().backward()
    optimizer.step()
    rng = np.random.default_rng(7)
    rng.random(5)
    path = tmp_path / "x.ckpt"
    record = {"config": {"network": "unet", "widths": [8, 16]}, "epochs": [{"loss": 0.5}]}
    torch.save(
        {
            "model": model.state_dict(),
            "optimizer": optimizer.state_dict(),
            "rng": rng.bit_generator.state,
            "record": record,
            "epoch": 3,
            "elapsed": 1.5,
        },
        path,
    )
    state = _load_resume_state(path)
    assert state["record"] == record and state["epoch"] == 3
    assert torch.equal(state["model"]["weight"], model.state_dict()["weight"])
    assert state["rng"].random() == rng.random()  # the stream goes on where it stopped


def test_a_crafted_checkpoint_runs_nothing(tmp_path):
    marker = tmp_path / "marker"
    path = tmp_path / "x.ckpt"
    torch.save(
        {"rng": _Call(exec, f"open({str(marker)!r}, 'w').write('ran')")}, path, pickle_protocol=2
    )
    with pytest.raises(
        ValueError, match=f"{path}: not a resumable state .*Unsupported global: GLOBAL exec"
    ):
        _load_resume_state(path)
    assert not marker.exists()
