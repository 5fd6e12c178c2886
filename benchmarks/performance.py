"""The performance table: ``python benchmarks/performance.py`` (``make bench``).

Every figure is measured in this one run, on shipped dataset scenes, under seeded random
actions with ``end_on_found`` off so that every env takes the same poses:

- renderers: the bare draw of the whole scene at 160x120 with ``renderer="gl"`` and with
  pybullet's TinyRenderer (``"tiny"``, ``getCameraImage``) at the same poses, and their ratio
  (and the ground-truth ``env.step`` with each);
- ``env.step`` with ground truth and ``renderer="gl"`` at each registered ID's resolution;
- ``env.step`` with each perception model and ``renderer="gl"``, as a ratio to the bare draw;
- the ground-truth gl step rate as a ratio to Miniworld's ``MiniWorld-FourRooms-v0`` at
  160x120 (headless; the optional ``peer`` extra, see ``benchmarks/miniworld_peer.py``;
  skipped with a message where it cannot be imported or run);

and with ``--renderer`` (default ``auto``: gl where an OpenGL context can be made):

- per aggregation method, projection + update milliseconds per frame;
- ego-map extraction milliseconds;
- the shared-trajectory evaluation of all paper rows as a ratio to one row;
- ``SubprocVecEnv`` throughput with 2 envs as a ratio to 1 env, and resident memory;
- PPO training steps per second (the shipped settings with 1 and 2 envs; the default
  ``PPOSettings``, 2 envs);
- the step cost on the smallest and the largest shipped apartment, and at other camera
  resolutions.

Where two things are compared they are timed in turn (step by step, or in alternating
chunks), so that drifts of the machine's speed hit both. Rows carry a ``target`` where one
applies. ``--out FILE.json`` also writes the rows. ``--quick`` runs every row with a few steps
(a smoke test of the same code paths; the numbers mean nothing). Run the full table on a
quiet machine: the ratios compare timings of the same run, but other load on the cores
still skews them.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import objnav_env  # noqa: F401  (registers the IDs)
from objnav_env import ENV_SPECS
from objnav_env.envs.config import EnvConfig
from objnav_env.scene.dataset.library import SPLITS, load_split, split_dir
from objnav_env.scene.io.scenes import load_scene
from objnav_env.sim.gl_renderer import gl_problem, resolve_renderer
from objnav_env.sim.simulator import Simulator

sys.path.insert(0, str(Path(__file__).resolve().parent))
import miniworld_peer  # noqa: E402
from methods import per_frame_costs, shared_ratio  # noqa: E402

#: (perception, method) of the env.step rows: each learned model with the paper's
#: probability-based method, the detector with a label-only one.
STEP_ROWS = (
    ("gt", "ground_truth"),
    ("noisy", "weighted_averaging"),
    ("seg_rgbd", "weighted_averaging"),
    ("seg_rgb", "weighted_averaging"),
    ("detector", "hits_views"),
)
FREE_RUN = {"task": {"end_on_found": False, "max_steps": 10**9}}
ROOT = Path(__file__).resolve().parents[1]
GROUND_TRUTH = {"perception": "gt", "method": "ground_truth"}

#: Targets, milliseconds or ratios as the strings say.
STEP_TARGETS = {"seg_rgbd": "<= 6 ms"}  # env.step with gl, per perception model
ID_TARGETS = {
    "ObjNav-v0": "<= 3 ms (aim 2 ms)",
    "ObjNavHD-v0": "<= 25 ms",
}  # gt env.step with gl, per env ID
PPO_TARGET = ">= 250 steps/s"
PEER_TARGET = ">= 0.7 (aim 1.0)"


@dataclass(frozen=True)
class Sizes:
    """How much each measurement runs.

    Attributes:
        steps: env steps per interleaved timing.
        ppo_steps: timed PPO training steps per row.
        episodes: val episodes of the aggregation and shared-trajectory rows.
        episode_steps: step limit of those episodes.
        probe_steps: env steps before each reading of the memory probe.
        chunk: steps per chunk where two things are timed in alternating chunks.
        ppo_rollout: if set, the PPO rollout over all envs (and minibatch) of every PPO row.
    """

    steps: int = 300
    ppo_steps: int = 2048
    episodes: int = 4
    episode_steps: int = 60
    probe_steps: int = 100
    chunk: int = 50
    ppo_rollout: int | None = None


#: ``--quick``: every row, a few steps each.
QUICK = Sizes(
    steps=4, ppo_steps=16, episodes=1, episode_steps=4, probe_steps=2, chunk=4, ppo_rollout=16
)


class Table:
    """Rows of (measure, value, unit, ratio, target), printed as they come."""

    def __init__(self) -> None:
        self.rows: list[dict[str, Any]] = []
        print(f"{'measure':72s} {'value':>9s} {'unit':9s} {'ratio':>7s}  target")

    def add(
        self, measure: str, value: float, unit: str, ratio: float | None = None, target: str = ""
    ) -> None:
        """Record and print a row (``ratio``: dimensionless, its meaning in ``measure``)."""
        self.rows.append(
            {
                "measure": measure,
                "value": round(value, 3),
                "unit": unit,
                "ratio": None if ratio is None else round(ratio, 3),
                "target": target,
            }
        )
        ratio_text = "" if ratio is None else f"{ratio:7.2f}"
        print(f"{measure:72s} {value:9.2f} {unit:9s} {ratio_text:>7s}  {target}", flush=True)

    def skip(self, measure: str, reason: str, target: str = "") -> None:
        """Record and print a row that could not be measured, and why (``value`` None)."""
        self.rows.append(
            {
                "measure": measure,
                "value": None,
                "unit": "",
                "ratio": None,
                "target": target,
                "skipped": reason,
            }
        )
        print(f"{measure:72s} skipped: {reason}", flush=True)


def make_env(split: str = "val", env_id: str = "ObjNav-v0", **kwargs: Any) -> gym.Env:
    """An env of ``env_id`` whose episodes run on past found decisions (same poses for all)."""
    return gym.make(f"objnav_env:{env_id}", split=split, **{**FREE_RUN, **kwargs})


def episode_index_of(split: str, scene: str) -> int:
    """Index of the first episode of ``split`` in ``scene``."""
    return next(i for i, e in enumerate(load_split(split).episodes) if e.scene == scene)


def raw_render_seconds(sim: Simulator, pose: Any) -> float:
    """Seconds of one bare draw of the whole scene from the camera of a robot at ``pose``
    ((x, y) metres, yaw radians): ``getCameraImage`` for the pybullet renderers (culling
    undone for it, untimed, and restored after), the one GL draw and readback for ``"gl"``."""
    view = sim.view_matrix(*pose)
    if sim.renderer == "gl":
        started = time.perf_counter()
        sim._gl.render(
            view, sim._projection
        )  # the bare draw (Simulator.raw_render is pybullet's only)
        return time.perf_counter() - started
    culled = sim.hidden
    sim.show_all()
    started = time.perf_counter()
    sim.raw_render(view)
    elapsed = time.perf_counter() - started
    sim.set_hidden(culled)
    return elapsed


def interleaved_steps(
    envs: dict[str, gym.Env],
    steps: int,
    episode_index: dict[str, int] | None = None,
    same_poses: bool = False,
) -> dict[str, tuple[float, float]]:
    """Mean seconds per ``env.step`` and per raw whole-scene render at the same pose
    (:func:`raw_render_seconds`), for each env, stepping the envs in turn (so that drifts of
    the machine's speed hit all alike) under seeded random actions (the same for envs with
    the same action space).

    Args:
        envs: the envs by name.
        steps: timed steps per env (after one warm-up step).
        episode_index: the episode of each env (default 0).
        same_poses: raise unless every env is at the same pose after every step.

    Returns:
        ``{name: (step seconds, raw render seconds)}``.
    """
    episode_index = episode_index or {}
    actions = {}
    for name, env in envs.items():
        env.reset(seed=0, options={"episode_index": episode_index.get(name, 0)})
        env.action_space.seed(0)
        actions[name] = [env.action_space.sample() for _ in range(steps + 1)]
        env.step(actions[name][0])  # warm-up (first-call allocations)
    step_time = dict.fromkeys(envs, 0.0)
    raw_time = dict.fromkeys(envs, 0.0)
    for index in range(1, steps + 1):
        poses = []
        for name, env in envs.items():
            started = time.perf_counter()
            pose = env.step(actions[name][index])[4]["pose"]
            step_time[name] += time.perf_counter() - started
            raw_time[name] += raw_render_seconds(env.unwrapped.sim, pose)
            poses.append(pose)
        if same_poses and any(not np.array_equal(poses[0], pose) for pose in poses):
            raise RuntimeError(
                f"the envs {list(envs)} took different poses at step {index}: {poses}"
            )
    return {name: (step_time[name] / steps, raw_time[name] / steps) for name in envs}


def close_all(envs: dict[str, gym.Env]) -> None:
    """Close every env of ``envs``."""
    for env in envs.values():
        env.close()


def peer_rates(
    env: gym.Env, peer: miniworld_peer.PeerProcess, steps: int, chunk: int
) -> tuple[float, float]:
    """Steps per second of ``env.step`` (this process) and of the Miniworld ``peer`` (its own
    process), timed in alternating chunks of ``chunk`` steps under random actions.

    Returns:
        (our steps/s, Miniworld's steps/s).
    """
    env.reset(seed=0, options={"episode_index": 0})
    env.action_space.seed(0)
    env.step(env.action_space.sample())  # warm-up (the peer warmed up when it started)
    ours = theirs = 0.0
    chunks = max(steps // chunk, 1)
    for _ in range(chunks):
        actions = [env.action_space.sample() for _ in range(chunk)]
        started = time.perf_counter()
        for action in actions:
            env.step(action)
        ours += time.perf_counter() - started
        theirs += peer.seconds(chunk)
    return chunks * chunk / ours, chunks * chunk / theirs


def ego_map_ms(steps: int, renderer: str = "auto") -> float:
    """Milliseconds of one ego-map observation (local + global crops), along random steps."""
    env = make_env(observation="ego_maps", renderer=renderer)
    env.reset(seed=0, options={"episode_index": 0})
    env.action_space.seed(0)
    base, elapsed = env.unwrapped, 0.0
    for _ in range(steps):
        env.step(env.action_space.sample())
        started = time.perf_counter()
        base.observation_type.observe(base)
        elapsed += time.perf_counter() - started
    env.close()
    return 1e3 * elapsed / steps


_MEMORY_PROBE = """
import gymnasium as gym, numpy as np, objnav_env
from pathlib import Path
def rss():
    line = [l for l in Path("/proc/self/status").read_text().splitlines() if l.startswith("VmRSS:")][0]
    return int(line.split()[1]) / 1024
before = rss()
envs = []
for index in range(3):
    env = gym.make("objnav_env:ObjNav-v0", split="val", perception={perception!r}, renderer={renderer!r},
                   task={{"end_on_found": False, "max_steps": 10**9}})
    env.reset(seed=index, options={{"episode_index": 20 * index}})
    env.action_space.seed(0)
    for _ in range({steps}):
        env.step(env.action_space.sample())
    envs.append(rss())
print(before, *envs)
"""


def env_memory_mb(perception: str, renderer: str = "auto", steps: int = 100) -> tuple[float, float]:
    """Resident memory, MB, of a fresh process hosting one env (after ``steps`` steps), and
    the growth per further env (different scenes) in that process, MB."""
    script = _MEMORY_PROBE.format(perception=perception, renderer=renderer, steps=steps)
    output = subprocess.run(
        [sys.executable, "-c", script], check=True, capture_output=True, text=True
    ).stdout.split()
    _, first, _, third = map(float, output[-4:])
    return first, (third - first) / 2


def vec_env_rates(
    steps: int, chunk: int = 50, renderer: str = "auto"
) -> tuple[dict[int, float], float]:
    """Env steps per second of ``SubprocVecEnv`` with 1 and with 2 envs (random actions),
    run in alternating chunks of ``chunk`` steps, and the resident memory of a worker, MB
    (SB3's worker imports torch)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    options = {"split": "val", "renderer": renderer, **FREE_RUN}
    vecs = {
        n: make_vec_env(
            "objnav_env:ObjNav-v0",
            n_envs=n,
            seed=0,
            env_kwargs=options,
            vec_env_cls=SubprocVecEnv,
            vec_env_kwargs={"start_method": "spawn"},
        )
        for n in (1, 2)
    }
    rng = np.random.default_rng(0)
    elapsed = dict.fromkeys(vecs, 0.0)
    for n, vec in vecs.items():
        vec.reset()
        vec.step(rng.uniform(-1, 1, size=(n, 2)).astype(np.float32))
    chunks = max(steps // chunk, 1)
    for _ in range(chunks):
        for n, vec in vecs.items():
            actions = rng.uniform(-1, 1, size=(chunk, n, 2)).astype(np.float32)
            started = time.perf_counter()
            for action in actions:
                vec.step(action)
            elapsed[n] += time.perf_counter() - started
    memory = resident_mb(vecs[1].processes[0].pid)
    for vec in vecs.values():
        vec.close()
    return {n: chunks * chunk * n / elapsed[n] for n in vecs}, memory


def resident_mb(pid: int) -> float:
    """Resident memory of process ``pid``, MB (NaN where /proc does not say)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def apartment_extremes() -> tuple[tuple[str, str, float], tuple[str, str, float]]:
    """(split, scene, room area m²) of the smallest and the largest shipped apartment."""
    areas = []
    for split in SPLITS:
        for name in sorted({e.scene for e in load_split(split).episodes}):
            scene = load_scene(split_dir(split) / f"{name}.json")
            area = sum(
                (r.bounds[2] - r.bounds[0]) * (r.bounds[3] - r.bounds[1]) for r in scene.rooms
            )
            areas.append((split, name, area))
    areas.sort(key=lambda a: a[2])
    return areas[0], areas[-1]


def resolution_groups() -> dict[tuple[int, int], list[str]]:
    """The registered env IDs (:data:`objnav_env.ENV_SPECS`) by camera resolution, pixels
    ``(width, height)``, in registration order."""
    groups: dict[tuple[int, int], list[str]] = {}
    for env_id, kwargs in ENV_SPECS.items():
        camera = EnvConfig.from_kwargs(**kwargs).camera
        groups.setdefault((camera.width, camera.height), []).append(env_id)
    return groups


# ----------------------------------------------------------------------------- sections
def renderer_rows(table: Table, sizes: Sizes) -> None:
    """The bare draw at 160x120 with gl and with tiny at the same poses, and the gt step with each."""
    envs = {
        name: make_env(renderer=name, width=160, height=120, **GROUND_TRUTH)
        for name in ("gl", "tiny")
    }
    timings = interleaved_steps(envs, sizes.steps, same_poses=True)
    scene = envs["gl"].unwrapped.assets.scene.name
    close_all(envs)
    (gl_step, gl_raw), (tiny_step, tiny_raw) = timings["gl"], timings["tiny"]
    table.add(
        f"raw render 160x120, tiny (getCameraImage, whole scene {scene})", tiny_raw * 1e3, "ms", 1.0
    )
    table.add(
        "raw render 160x120, gl (one draw + readback; ratio tiny / gl)",
        gl_raw * 1e3,
        "ms",
        tiny_raw / gl_raw,
    )
    table.add("env.step 160x120, gt, tiny", tiny_step * 1e3, "ms", 1.0)
    table.add(
        "env.step 160x120, gt, gl (ratio tiny / gl)", gl_step * 1e3, "ms", tiny_step / gl_step
    )


def id_rows(table: Table, sizes: Sizes) -> None:
    """The gt step with gl at each registered ID's resolution (the first ID of each, with its own
    options: ObjNavHD-v0 also maps at 3 cm), one env alone in the process at a time, as the
    targets are a single env's."""
    groups = resolution_groups()
    for (width, height), ids in groups.items():
        env = make_env(env_id=ids[0], renderer="gl", **GROUND_TRUTH)
        step, raw = interleaved_steps({ids[0]: env}, sizes.steps)[ids[0]]
        env.close()
        target = "; ".join(ID_TARGETS[i] for i in ids if i in ID_TARGETS)
        table.add(
            f"env.step, gt, gl, {width}x{height} ({', '.join(ids)}; ratio to draw)",
            step * 1e3,
            "ms",
            step / raw,
            target,
        )


def model_rows(table: Table, sizes: Sizes) -> None:
    """``env.step`` with each perception model and gl, as a ratio to the bare gl draw."""
    envs = {p: make_env(perception=p, method=a, renderer="gl") for p, a in STEP_ROWS}
    timings = interleaved_steps(envs, sizes.steps)
    scene = envs["gt"].unwrapped.assets.scene.name
    close_all(envs)
    raw = float(np.mean([r for _, r in timings.values()]))
    table.add(f"raw render, gl, whole scene ({scene}, reference)", raw * 1e3, "ms", 1.0)
    for perception, method in STEP_ROWS:
        step, own_raw = timings[perception]
        table.add(
            f"env.step, {perception} + {method}, gl",
            step * 1e3,
            "ms",
            step / own_raw,
            STEP_TARGETS.get(perception, ""),
        )


#: A second process that steps a seg_rgbd env until it is killed (the other core's load).
_BUSY_WORKER = """
import sys, gymnasium as gym, objnav_env
env = gym.make("objnav_env:ObjNav-v0", split="val", perception="seg_rgbd", method="weighted_averaging",
               torch_threads=int(sys.argv[1]), task={"end_on_found": False, "max_steps": 10**9})
env.reset(seed=1)
print("ready", flush=True)
while True:
    env.step(env.action_space.sample())
"""


def busy_rows(table: Table, sizes: Sizes, renderer: str) -> None:
    """The seg_rgbd + weighted_averaging step while a second process steps the same kind of env
    on the other core, as in a 2-worker vector env: with one torch thread per forward pass
    (``torch_threads=1``, the default) and with two (torch's own default on 2 cores)."""
    for threads in (1, 2):
        worker = subprocess.Popen(
            [sys.executable, "-c", _BUSY_WORKER, str(threads)], stdout=subprocess.PIPE, text=True
        )
        try:
            assert worker.stdout is not None and worker.stdout.readline().strip() == "ready"
            env = make_env(
                perception="seg_rgbd",
                method="weighted_averaging",
                renderer=renderer,
                torch_threads=threads,
            )
            step, _ = interleaved_steps({"busy": env}, sizes.steps)["busy"]
            env.close()
        finally:
            worker.kill()
            worker.wait()
        table.add(
            f"env.step, seg_rgbd + weighted_averaging, other core busy, torch_threads={threads}",
            step * 1e3,
            "ms",
        )


def peer_rows(table: Table, sizes: Sizes) -> None:
    """The gt gl step rate at 160x120 against Miniworld's FourRooms at 160x120 (alternating chunks)."""
    peer_label = f"{miniworld_peer.PEER_ID} env.step, 160x120 (peer, headless)"
    ratio_label = "env.step rate, ObjNav-v0 gt gl 160x120 (ratio to Miniworld's)"
    reason = miniworld_peer.problem()
    if reason is None:
        env = make_env(renderer="gl", width=160, height=120, **GROUND_TRUTH)
        try:
            with miniworld_peer.PeerProcess(160, 120) as peer:
                ours, theirs = peer_rates(env, peer, sizes.steps, min(sizes.chunk, sizes.steps))
        except miniworld_peer.PeerError as error:
            reason = f"Miniworld could not run: {error}"
        finally:
            env.close()
    if reason is not None:
        table.skip(peer_label, reason)
        table.skip(ratio_label, reason, PEER_TARGET)
        return
    table.add(peer_label, theirs, "steps/s")
    table.add(ratio_label, ours, "steps/s", ours / theirs, PEER_TARGET)


def ppo_rows(table: Table, sizes: Sizes, renderer: str) -> None:
    """PPO training steps/s: the shipped settings with 1 and 2 envs; the defaults with 2, also with
    SB3's ``SubprocVecEnv`` and with 64- and 128-px crops."""
    from ppo_throughput import steps_per_second

    from objnav_env.agents.ppo.settings import PPOSettings

    def with_renderer(settings: PPOSettings) -> PPOSettings:
        return replace(settings, env_options={**settings.env_options, "renderer": renderer})

    shipped = with_renderer(
        PPOSettings.load(ROOT / "agents" / "ppo" / "checkpoints" / "ppo_gt.json")
    )
    for n in (1, 2):
        rollout, batch = (
            (512, 256) if sizes.ppo_rollout is None else (sizes.ppo_rollout, sizes.ppo_rollout)
        )
        rate = steps_per_second(
            replace(shipped, n_envs=n, n_steps=rollout // n, batch_size=batch), sizes.ppo_steps
        )
        table.add(f"PPO training (shipped settings), {n} env(s)", rate, "steps/s")
    default = replace(with_renderer(PPOSettings()), n_envs=2)
    if sizes.ppo_rollout is not None:
        default = replace(default, n_steps=sizes.ppo_rollout // 2, batch_size=sizes.ppo_rollout)
    rate = steps_per_second(default, sizes.ppo_steps)
    table.add("PPO training (default PPOSettings), 2 envs", rate, "steps/s", None, PPO_TARGET)
    subproc = steps_per_second(replace(default, vec_env="subproc"), sizes.ppo_steps)
    table.add(
        "PPO training (defaults, vec_env='subproc'), 2 envs (ratio inline / subproc)",
        subproc,
        "steps/s",
        rate / subproc,
    )
    for pixels in (64, 128):  # the paper's crops are 128 px
        ego_maps = {**default.env_options.get("ego_maps", {}), "pixels": pixels}
        wider = replace(default, env_options={**default.env_options, "ego_maps": ego_maps})
        table.add(
            f"PPO training (defaults, {pixels}-px crops), 2 envs",
            steps_per_second(wider, sizes.ppo_steps),
            "steps/s",
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, help=f"env steps per timing (default {Sizes.steps})")
    parser.add_argument(
        "--ppo-steps", type=int, help=f"timed PPO steps per row (default {Sizes.ppo_steps})"
    )
    parser.add_argument(
        "--renderer",
        default="auto",
        help="renderer of the rows that do not name one (auto, gl, tiny, egl; default auto)",
    )
    parser.add_argument(
        "--quick", action="store_true", help="every row with a few steps (a smoke test)"
    )
    parser.add_argument("--out", type=Path, help="also write the rows as JSON")
    args = parser.parse_args()
    sizes = QUICK if args.quick else Sizes()
    sizes = replace(
        sizes,
        **{
            k: v for k, v in (("steps", args.steps), ("ppo_steps", args.ppo_steps)) if v is not None
        },
    )
    renderer = resolve_renderer(args.renderer)
    print(
        f"renderer of the rows that name none: {renderer} (--renderer {args.renderer})"
        + (" -- quick run: the numbers mean nothing" if args.quick else "")
    )
    table = Table()

    # --- renderers, registered resolutions, perception models, the peer (all with gl)
    problem = gl_problem()
    if problem is None:
        renderer_rows(table, sizes)
        id_rows(table, sizes)
        model_rows(table, sizes)
        peer_rows(table, sizes)
    else:
        table.skip("every renderer='gl' row", f"no OpenGL context can be made: {problem}")

    # --- aggregation, ego maps, shared trajectories
    costs = per_frame_costs(
        "seg_rgbd", sizes.episodes, sizes.episode_steps, verbose=False, renderer=renderer
    )
    for key, value in costs.items():
        if key in ("render", "projection", "gather"):
            continue
        table.add(
            f"projection + gather + update, {key}",
            costs["projection"] + costs["gather"] + value,
            "ms/frame",
        )
    table.add(
        "ego-map extraction (local + global crops, 64 px)",
        ego_map_ms(max(sizes.steps // 2, 1), renderer),
        "ms",
    )
    shared = shared_ratio(
        "seg_rgbd", sizes.episodes, sizes.episode_steps, verbose=False, renderer=renderer
    )
    table.add(
        "shared trajectory, all 12 rows vs one row",
        shared["all"],
        "ms/step",
        shared["ratio"],
        "<= 1.5",
    )

    # --- workers, memory, PPO
    rates, memory = vec_env_rates(2 * sizes.steps, sizes.chunk, renderer)
    table.add("SubprocVecEnv, 1 env", rates[1], "steps/s", 1.0)
    table.add("SubprocVecEnv, 2 envs", rates[2], "steps/s", rates[2] / rates[1], ">= 1.7")
    table.add("resident memory, SB3 SubprocVecEnv worker (imports torch)", memory, "MB")
    for perception in ("gt", "seg_rgbd"):
        process, per_env = env_memory_mb(perception, renderer, sizes.probe_steps)
        table.add(
            f"resident memory, process with one {perception} env",
            process,
            "MB",
            None,
            "<= 300" if perception == "gt" else "",
        )
        table.add(f"resident memory, each further {perception} env", per_env, "MB")
    busy_rows(table, sizes, renderer)
    ppo_rows(table, sizes, renderer)

    # --- apartment size and resolution
    extremes = apartment_extremes()
    envs = {name: make_env(split=split, renderer=renderer) for split, name, _ in extremes}
    timings = interleaved_steps(
        envs, sizes.steps, {name: episode_index_of(split, name) for split, name, _ in extremes}
    )
    close_all(envs)
    for _, name, area in extremes:
        step, raw_here = timings[name]
        table.add(
            f"env.step, gt, {renderer}, {name} ({area:.0f} m2; ratio to its raw render)",
            step * 1e3,
            "ms",
            step / raw_here,
        )
        table.add(f"raw render, {renderer}, whole scene, {name}", raw_here * 1e3, "ms")
    (_, small, _), (_, large, _) = extremes
    table.add(
        "env.step largest / smallest apartment",
        timings[large][0] * 1e3,
        "ms",
        timings[large][0] / timings[small][0],
        "<= 1.2",
    )
    table.add(
        "raw render largest / smallest apartment",
        timings[large][1] * 1e3,
        "ms",
        timings[large][1] / timings[small][1],
    )
    for width, height in ((80, 60), (320, 240), (640, 480)):
        env = make_env(width=width, height=height, renderer=renderer)
        step, raw_here = interleaved_steps(
            {"env": env}, max(sizes.steps // 4, min(20, sizes.steps))
        )["env"]
        env.close()
        table.add(
            f"env.step, gt, {renderer}, {width}x{height} (ratio to its raw render)",
            step * 1e3,
            "ms",
            step / raw_here,
        )

    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(table.rows, indent=1))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
