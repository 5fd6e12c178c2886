"""Train a segmentation model on rendered frames.

Example:
    python -m objnav_env.pipelines.train_perception --model seg_rgbd --frames data/frames --epochs 12

Writes ``<out>/<model>.pt`` (weights + architecture, loadable by
:class:`~objnav_env.perception.learned.LearnedSegmentation`), ``<out>/<model>.train.json``
(settings, per-epoch loss and test mIoU, wall time) and a resumable checkpoint
``<checkpoint-dir>/<model>.ckpt`` (default ``runs/perception``) after every epoch (``--resume``
continues from it).
``--out`` defaults to ``results/perception``; ``--update-shipped`` writes into the shipped
``objnav_env/perception/weights/`` instead.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch.nn import functional as F
from tqdm import tqdm

from objnav_env.core.categories import CATEGORIES
from objnav_env.core.validation import check_choice, check_int, check_number
from objnav_env.perception.learned import WEIGHTS_DIR
from objnav_env.perception.networks import (
    ARCHITECTURES,
    MODELS,
    parameter_count,
    to_tensors,
)
from objnav_env.pipelines._outputs import RESULTS_DIR, add_update_shipped, output_path
from objnav_env.pipelines._parser import CommandParser
from objnav_env.pipelines.render_frames import FrameSet

#: The loss's class weightings (``TrainConfig.class_weighting``).
CLASS_WEIGHTINGS = ("none", "inverse_sqrt", "median_frequency")


def class_weighting_name(value: bool | str, label: str = "class weighting") -> str:
    """A class weighting as a ``CLASS_WEIGHTINGS`` name; the bools of older records read as
    "inverse_sqrt" (True) and "none" (False).

    Raises:
        ValueError: an unknown name.
    """
    if isinstance(value, bool):
        return "inverse_sqrt" if value else "none"
    check_choice(label, value, CLASS_WEIGHTINGS)
    return value


@dataclass(frozen=True)
class TrainConfig:
    """Training settings (all stored in the training record).

    Attributes:
        model: shipped model name (``seg_rgb`` or ``seg_rgbd``).
        widths: encoder stage widths.
        epochs: passes over the training frames.
        batch_size: frames per step.
        crop: (width, height) of random training crops, pixels.
        learning_rate: AdamW peak learning rate (cosine decay).
        weight_decay: AdamW weight decay.
        seed: torch and numpy seed of the run.
        threads: torch CPU threads (set by the command line, not by :func:`train`).
        class_weighting: how the loss weights the classes (a ``CLASS_WEIGHTINGS`` name):
            "inverse_sqrt" (inverse square-root pixel frequency, clipped to [0.2, 5]),
            "median_frequency" (median-frequency balancing, the default of ESANet's training
            script, the EMSANet lineage the paper uses) or "none". ``True`` and ``False``
            (older records) read as "inverse_sqrt" and "none".
        architecture: the network (an ``ARCHITECTURES`` name); "" is the model's own
            (``MODELS[model]``).
        name: the output name (``<name>.pt``, ``<name>.train.json``); "" is ``model``.
        label_smoothing: cross-entropy label smoothing (fraction of the target mass spread
            over the classes; 0 is none).
        snapshots: epochs after which the weights are also written as ``<name>_e<epoch>.pt``
            (the perception sweep evaluates a model along its schedule).
        augment: jitter brightness and contrast and flip half the batches (the random crops
            stay either way); False lets a long schedule memorise the training frames.
    """

    model: str = "seg_rgbd"
    widths: tuple[int, ...] = (12, 24, 48, 64)
    epochs: int = 12
    batch_size: int = 16
    crop: tuple[int, int] = (96, 72)
    learning_rate: float = 3e-3
    weight_decay: float = 1e-4
    seed: int = 0
    threads: int = 2
    class_weighting: str = "inverse_sqrt"
    architecture: str = ""
    name: str = ""
    label_smoothing: float = 0.0
    snapshots: tuple[int, ...] = ()
    augment: bool = True

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"unknown model {self.model!r}; known: {', '.join(MODELS)}")
        if self.architecture and self.architecture not in ARCHITECTURES:
            known = ", ".join(ARCHITECTURES.names())
            raise ValueError(f"unknown architecture {self.architecture!r}; known: {known}")
        check_number("TrainConfig.label_smoothing", self.label_smoothing, 0.0, 0.5)
        object.__setattr__(
            self,
            "class_weighting",
            class_weighting_name(self.class_weighting, "TrainConfig.class_weighting"),
        )
        object.__setattr__(self, "snapshots", tuple(self.snapshots))
        object.__setattr__(self, "widths", tuple(self.widths))
        object.__setattr__(self, "crop", tuple(self.crop))
        for name in ("epochs", "batch_size"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"TrainConfig.{name} must be a positive integer, got {value!r}")
        for epoch in self.snapshots:
            check_int("TrainConfig.snapshots[]", epoch, 1, self.epochs)

    @property
    def network(self) -> str:
        """The architecture trained."""
        return self.architecture or MODELS[self.model]

    @property
    def output_name(self) -> str:
        """The name of the written weights and record."""
        return self.name or self.model


def class_weights(semantic: np.ndarray, classes: int, mode: str = "inverse_sqrt") -> torch.Tensor:
    """Per-class loss weights from the training labels.

    Args:
        semantic: (N, H, W) class indices of the training frames.
        classes: number of classes.
        mode: "inverse_sqrt": 1 / sqrt(pixel frequency), mean 1, clipped to [0.2, 5];
            "median_frequency": median(f) / f_c, where f_c is class c's pixel count over the
            pixels of the frames that show c (Eigen & Fergus 2015). Void (index 0, the
            absence of a label) and classes no frame shows keep weight 1 and stay out of
            the median.
    """
    if mode == "inverse_sqrt":
        counts = np.bincount(semantic.ravel(), minlength=classes).astype(np.float64) + 1.0
        weights = 1.0 / np.sqrt(counts / counts.sum())
        weights /= weights.mean()
        return torch.as_tensor(np.clip(weights, 0.2, 5.0), dtype=torch.float32)
    check_choice("class weighting", mode, ("inverse_sqrt", "median_frequency"))
    per_frame = np.stack(
        [np.bincount(frame.ravel(), minlength=classes) for frame in semantic]
    ).astype(np.float64)
    shown_in = (per_frame > 0) * float(semantic[0].size)
    seen = shown_in.sum(axis=0) > 0
    seen[0] = False
    frequency = np.where(seen, per_frame.sum(axis=0) / np.maximum(shown_in.sum(axis=0), 1.0), 0.0)
    weights = np.ones(classes)
    weights[seen] = np.median(frequency[seen]) / frequency[seen]
    return torch.as_tensor(weights, dtype=torch.float32)


def _batches(frames: FrameSet, config: TrainConfig, rng: np.random.Generator):
    """Random crops, with horizontal flips and brightness/contrast jitter if ``config.augment``."""
    order = rng.permutation(len(frames))
    width, height = config.crop
    full_h, full_w = frames.semantic.shape[1:]
    for start in range(0, len(order) - config.batch_size + 1, config.batch_size):
        index = order[start : start + config.batch_size]
        x0 = rng.integers(0, full_w - width + 1)
        y0 = rng.integers(0, full_h - height + 1)
        window = (index, slice(y0, y0 + height), slice(x0, x0 + width))
        rgb = frames.rgb[window].astype(np.float32)
        depth = frames.depth[window].astype(np.float32) / 1000.0
        labels = frames.semantic[window].astype(np.int64)
        if config.augment:
            gain = rng.uniform(0.7, 1.3, size=(len(index), 1, 1, 1))
            bias = rng.uniform(-25, 25, size=(len(index), 1, 1, 1))
            rgb = np.clip(rgb * gain + bias, 0, 255)
            if rng.random() < 0.5:
                rgb, depth, labels = rgb[:, :, ::-1], depth[:, :, ::-1], labels[:, :, ::-1]
        rgb_t, depth_t = to_tensors(np.ascontiguousarray(rgb), np.ascontiguousarray(depth))
        yield rgb_t, depth_t, torch.as_tensor(np.ascontiguousarray(labels))


@torch.no_grad()
def predict(model: torch.nn.Module, frames: FrameSet, batch_size: int = 32) -> np.ndarray:
    """(N, H, W) uint8 argmax predictions over a frame set."""
    model.eval()
    out = []
    for start in range(0, len(frames), batch_size):
        rgb, depth = to_tensors(
            frames.rgb[start : start + batch_size], frames.depth_metres[start : start + batch_size]
        )
        out.append(model(rgb, depth).argmax(1).to(torch.uint8).numpy())
    return np.concatenate(out)


def mean_iou(predicted: np.ndarray, target: np.ndarray, classes: int) -> float:
    """Mean IoU over classes present in the target or prediction (void excluded)."""
    index = target.astype(np.int64) * classes + predicted
    confusion = np.bincount(index.ravel(), minlength=classes * classes).reshape(classes, classes)
    intersection = np.diag(confusion)[1:]
    union = (confusion.sum(0) + confusion.sum(1) - np.diag(confusion))[1:]
    present = union > 0
    return float((intersection[present] / union[present]).mean())


#: Where the resumable per-epoch checkpoint goes by default (relative to the working directory).
CHECKPOINT_DIR = Path("runs/perception")


def _load_resume_state(checkpoint: Path) -> dict:
    """A resumable ``.ckpt``, loaded with torch's ``weights_only`` unpickler (tensors and plain
    values only, so a shared checkpoint runs no code), its ``rng`` rebuilt from the generator
    state it saves.

    Raises:
        ValueError: the file holds more than that (a crafted file, or one written before the
            generator was saved as its state), naming it and what to do.
    """
    import pickle

    try:
        state = torch.load(checkpoint, map_location="cpu", weights_only=True)
        rng = np.random.default_rng()
        rng.bit_generator.state = state["rng"]
    except (pickle.UnpicklingError, KeyError, TypeError, ValueError) as error:
        lines = [line.strip() for line in str(error).splitlines() if line.strip()]
        said = [line for line in lines if line.startswith("WeightsUnpickler error")]
        reason = (said or lines or [type(error).__name__])[0]
        raise ValueError(
            f"{checkpoint}: not a resumable state this version reads with weights_only ({reason}); "
            "delete it to train afresh"
        ) from None
    return {**state, "rng": rng}


def train(
    config: TrainConfig,
    frames_dir: Path,
    out: Path,
    resume: bool = False,
    checkpoint_dir: Path = CHECKPOINT_DIR,
) -> dict:
    """Train one model; returns the training record (also written next to the weights).

    Args:
        config: the training settings.
        frames_dir: folder with ``train.npz`` and ``test.npz`` (``render_frames``).
        out: folder of ``<model>.pt`` and ``<model>.train.json``.
        resume: continue from the checkpoint in ``checkpoint_dir`` if there is one.
        checkpoint_dir: folder of the resumable ``<model>.ckpt``, written after every epoch.

    Raises:
        ValueError: the training set holds fewer frames than one batch.
    """
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    train_set = FrameSet.load(frames_dir / "train.npz")
    test_set = FrameSet.load(frames_dir / "test.npz")
    classes = len(CATEGORIES)
    model = ARCHITECTURES.build(config.network, classes=classes, widths=config.widths)
    optimizer = torch.optim.AdamW(
        model.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay
    )
    steps_per_epoch = len(train_set) // config.batch_size
    if steps_per_epoch == 0:
        raise ValueError(
            f"{frames_dir / 'train.npz'}: {len(train_set)} training frames make no batch of "
            f"{config.batch_size}; render more frames "
            f"(python -m objnav_env.pipelines.render_frames) "
            f"or lower --batch-size to at most {max(len(train_set), 1)}"
        )
    schedule = torch.optim.lr_scheduler.OneCycleLR(
        optimizer, config.learning_rate, total_steps=config.epochs * steps_per_epoch
    )
    weights = (
        None
        if config.class_weighting == "none"
        else class_weights(train_set.semantic, classes, config.class_weighting)
    )
    checkpoint = checkpoint_dir / f"{config.output_name}.ckpt"
    record = {
        "config": asdict(config),
        "frames": {"train": len(train_set), "test": len(test_set)},
        "epochs": [],
        "parameters": parameter_count(model),
    }
    first_epoch, elapsed = 0, 0.0
    if resume and checkpoint.exists():
        state = _load_resume_state(checkpoint)
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        schedule.load_state_dict(state["schedule"])
        rng = state["rng"]
        record, first_epoch, elapsed = state["record"], state["epoch"] + 1, state["elapsed"]
    for epoch in range(first_epoch, config.epochs):
        started = time.perf_counter()
        model.train()
        losses = []
        bar = tqdm(
            _batches(train_set, config, rng),
            total=steps_per_epoch,
            desc=f"{config.model} epoch {epoch + 1}/{config.epochs}",
        )
        for rgb, depth, labels in bar:
            loss = F.cross_entropy(
                model(rgb, depth), labels, weight=weights, label_smoothing=config.label_smoothing
            )
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            schedule.step()
            losses.append(loss.item())
            bar.set_postfix(loss=f"{np.mean(losses[-20:]):.3f}")
        elapsed += time.perf_counter() - started
        # Monitor on an evenly spaced subset of the test frames (the full set is reported by calibrate).
        monitor = FrameSet(
            *(
                a[:: max(1, len(test_set) // 400)]
                for a in (test_set.rgb, test_set.depth, test_set.semantic)
            )
        )
        miou = mean_iou(predict(model, monitor), monitor.semantic, classes)
        record["epochs"].append(
            {
                "epoch": epoch + 1,
                "loss": round(float(np.mean(losses)), 4),
                "test_miou": round(miou, 4),
                "seconds": round(elapsed, 1),
            }
        )
        print(json.dumps(record["epochs"][-1]))
        if epoch + 1 in config.snapshots:
            save_weights(model, config, out / f"{config.output_name}_e{epoch + 1}.pt")
        checkpoint.parent.mkdir(parents=True, exist_ok=True)
        torch.save(
            {
                "model": model.state_dict(),
                "optimizer": optimizer.state_dict(),
                "schedule": schedule.state_dict(),
                "rng": rng.bit_generator.state,
                "record": record,
                "epoch": epoch,
                "elapsed": elapsed,
            },
            checkpoint,
        )
    record["train_seconds"] = round(elapsed, 1)
    save_weights(model, config, out / f"{config.output_name}.pt")
    (out / f"{config.output_name}.train.json").write_text(json.dumps(record, indent=1))
    return record


def save_weights(model: torch.nn.Module, config: TrainConfig, path: Path) -> None:
    """Weights with their architecture, widths and classes (what ``load_model`` reads)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(
        {
            "architecture": config.network,
            "widths": list(config.widths),
            "classes": list(CATEGORIES),
            "state_dict": model.state_dict(),
        },
        path,
    )


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description="Train a segmentation model on rendered frames.")
    parser.add_argument("--model", default="seg_rgbd", choices=sorted(MODELS))
    parser.add_argument("--frames", type=Path, default=Path("data/frames"))
    parser.add_argument(
        "--out", type=Path, help=f"weights folder (default {RESULTS_DIR / 'perception'})"
    )
    add_update_shipped(parser, "weights/<model>.pt and <model>.train.json")
    parser.add_argument("--epochs", type=int, default=TrainConfig.epochs)
    parser.add_argument("--batch-size", type=int, default=TrainConfig.batch_size)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument(
        "--checkpoint-dir",
        type=Path,
        default=CHECKPOINT_DIR,
        help=f"per-epoch checkpoint folder (default {CHECKPOINT_DIR})",
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue from <checkpoint-dir>/<model>.ckpt"
    )
    parser.add_argument(
        "--class-weighting",
        choices=CLASS_WEIGHTINGS,
        default=TrainConfig.class_weighting,
        help="loss weights per class (default %(default)s)",
    )
    parser.add_argument(
        "--no-class-weights",
        action="store_true",
        help="plain cross-entropy (= --class-weighting none)",
    )
    args = parser.parse_args(argv)
    default = RESULTS_DIR / "perception"
    out = output_path(parser, args.out, args.update_shipped, shipped=WEIGHTS_DIR, default=default)
    try:
        config = TrainConfig(
            model=args.model,
            epochs=args.epochs,
            batch_size=args.batch_size,
            seed=args.seed,
            threads=args.threads,
            class_weighting="none" if args.no_class_weights else args.class_weighting,
        )
        torch.set_num_threads(config.threads)
        record = train(config, args.frames, out, args.resume, args.checkpoint_dir)
    except ValueError as error:  # settings or frames that cannot train: the message says which
        parser.error(str(error))
    print(
        f"trained {args.model}: test mIoU {record['epochs'][-1]['test_miou']:.3f} in {record['train_seconds']:.0f} s"
    )
    print(f"wrote {out / f'{args.model}.pt'}")


if __name__ == "__main__":
    main()
