"""The performance table: ``python benchmarks/performance.py`` (``make bench``).

Every figure is measured in this one run, on shipped dataset scenes, at the env's default
settings (160x120 TinyRenderer camera, 5 cm map cells), under random continuous actions
with ``end_on_found`` off so that every env takes the same poses:

- the raw pybullet ``getCameraImage`` of the env's camera on the whole scene (the
  reference), and ``env.step`` with each perception model as a ratio to it;
- per aggregation method, projection + update milliseconds per frame;
- ego-map extraction milliseconds;
- the shared-trajectory evaluation of all paper rows as a ratio to one row;
- ``SubprocVecEnv`` throughput with 2 envs as a ratio to 1 env, and the resident memory
  of one env's worker process;
- PPO training steps per second;
- the step cost on the smallest and the largest shipped apartment, and at other camera
  resolutions.

``--out FILE.json`` also writes the rows. Run it on a quiet machine: the ratios compare
timings of the same run, but other load on the cores still skews them.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import numpy as np

import objnav_env  # noqa: F401  (registers the IDs)
from objnav_env.scene.dataset.library import SPLITS, load_split, split_dir
from objnav_env.scene.io.scenes import load_scene

sys.path.insert(0, str(Path(__file__).resolve().parent))
from aggregators import per_frame_costs, shared_ratio
from ppo_throughput import steps_per_second

#: (perception, aggregator) of the env.step rows: each learned model with the paper's
#: probability-based method, the detector with a label-only one.
STEP_ROWS = (
    ("gt", "ground_truth"),
    ("noisy", "weighted_averaging"),
    ("seg_rgbd", "weighted_averaging"),
    ("seg_rgb", "weighted_averaging"),
    ("detector", "hits_views"),
)
FREE_RUN = {"task": {"end_on_found": False, "max_steps": 10**9}}


class Table:
    """Rows of (measure, value, unit, ratio, target), printed as they come."""

    def __init__(self) -> None:
        self.rows: list[dict] = []
        print(f"{'measure':58s} {'value':>9s} {'unit':9s} {'ratio':>7s}  target")

    def add(self, measure: str, value: float, unit: str, ratio: float | None = None, target: str = "") -> None:
        self.rows.append({"measure": measure, "value": round(value, 3), "unit": unit,
                          "ratio": None if ratio is None else round(ratio, 3), "target": target})
        ratio_text = "" if ratio is None else f"{ratio:7.2f}"
        print(f"{measure:58s} {value:9.2f} {unit:9s} {ratio_text:>7s}  {target}", flush=True)


def make_env(split: str = "val", env_id: str = "ObjNav-v0", **kwargs) -> gym.Env:
    """An env of ``env_id`` whose episodes run on past found decisions (same poses for all)."""
    return gym.make(f"objnav_env:{env_id}", split=split, **{**FREE_RUN, **kwargs})


def episode_index_of(split: str, scene: str) -> int:
    return next(i for i, e in enumerate(load_split(split).episodes) if e.scene == scene)


def interleaved_steps(envs: dict[str, gym.Env], steps: int, episode_index: dict[str, int] | None = None) -> dict[str, tuple[float, float]]:
    """Mean seconds per ``env.step`` and per raw whole-scene render at the same pose, for
    each env, stepping the envs in turn (so that drifts of the machine's speed hit all
    alike) under the same seeded random actions.

    Returns:
        ``{name: (step seconds, raw render seconds)}``.
    """
    episode_index = episode_index or {}
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(steps + 1, 2)).astype(np.float32)
    for name, env in envs.items():
        env.reset(seed=0, options={"episode_index": episode_index.get(name, 0)})
        env.step(actions[0])  # warm-up (first-call allocations)
    step_time = dict.fromkeys(envs, 0.0)
    raw_time = dict.fromkeys(envs, 0.0)
    for action in actions[1:]:
        for name, env in envs.items():
            started = time.perf_counter()
            pose = env.step(action)[4]["pose"]
            step_time[name] += time.perf_counter() - started
            sim = env.unwrapped.sim
            culled = sim.hidden
            sim.show_all()  # untimed, and restored below so the next step culls as usual
            view = sim.view_matrix(*pose)
            started = time.perf_counter()
            sim.raw_render(view)
            raw_time[name] += time.perf_counter() - started
            sim.set_hidden(culled)
    return {name: (step_time[name] / steps, raw_time[name] / steps) for name in envs}


def ego_map_ms(steps: int) -> float:
    env = make_env(observation="ego_maps")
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
    env = gym.make("objnav_env:ObjNav-v0", split="val", perception={perception!r}, task={{"end_on_found": False, "max_steps": 10**9}})
    env.reset(seed=index, options={{"episode_index": 20 * index}})
    env.action_space.seed(0)
    for _ in range(100):
        env.step(env.action_space.sample())
    envs.append(rss())
print(before, *envs)
"""


def env_memory_mb(perception: str) -> tuple[float, float]:
    """Resident memory, MB, of a fresh process hosting one env (after 100 steps), and the
    growth per further env (different scenes) in that process."""
    import subprocess

    output = subprocess.run([sys.executable, "-c", _MEMORY_PROBE.format(perception=perception)], check=True,
                            capture_output=True, text=True).stdout.split()
    before, first, _, third = map(float, output[-4:])
    del before
    return first, (third - first) / 2


def vec_env_rates(steps: int, chunk: int = 50) -> tuple[dict[int, float], float]:
    """Env steps per second of ``SubprocVecEnv`` with 1 and with 2 envs (random actions),
    run in alternating chunks of ``chunk`` steps, and the resident memory of a worker, MB
    (SB3's worker imports torch)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vecs = {
        n: make_vec_env("objnav_env:ObjNav-v0", n_envs=n, seed=0, env_kwargs={"split": "val", **FREE_RUN},
                        vec_env_cls=SubprocVecEnv, vec_env_kwargs={"start_method": "spawn"})
        for n in (1, 2)
    }
    rng = np.random.default_rng(0)
    elapsed = dict.fromkeys(vecs, 0.0)
    for n, vec in vecs.items():
        vec.reset()
        vec.step(rng.uniform(-1, 1, size=(n, 2)).astype(np.float32))
    for _ in range(max(steps // chunk, 1)):
        for n, vec in vecs.items():
            actions = rng.uniform(-1, 1, size=(chunk, n, 2)).astype(np.float32)
            started = time.perf_counter()
            for action in actions:
                vec.step(action)
            elapsed[n] += time.perf_counter() - started
    memory = resident_mb(vecs[1].processes[0].pid)
    for vec in vecs.values():
        vec.close()
    chunks = max(steps // chunk, 1)
    return {n: chunks * chunk * n / elapsed[n] for n in vecs}, memory


def resident_mb(pid: int) -> float:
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
            area = sum((r.bounds[2] - r.bounds[0]) * (r.bounds[3] - r.bounds[1]) for r in scene.rooms)
            areas.append((split, name, area))
    areas.sort(key=lambda a: a[2])
    return areas[0], areas[-1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300, help="env steps per timing")
    parser.add_argument("--ppo-steps", type=int, default=2048)
    parser.add_argument("--out", type=Path, help="also write the rows as JSON")
    args = parser.parse_args()
    table = Table()

    # --- env.step against the raw render, per perception model (all envs at the same poses)
    envs = {perception: make_env(perception=perception, aggregator=aggregator) for perception, aggregator in STEP_ROWS}
    timings = interleaved_steps(envs, args.steps)
    scene = envs["gt"].unwrapped.assets.scene.name
    for env in envs.values():
        env.close()
    raw = float(np.mean([r for _, r in timings.values()]))
    table.add(f"raw getCameraImage, whole scene ({scene}, reference)", raw * 1e3, "ms", 1.0)
    targets = {"gt": "<= 1.25", "seg_rgbd": "<= 2"}
    for perception, aggregator in STEP_ROWS:
        step, own_raw = timings[perception]
        table.add(f"env.step, {perception} + {aggregator}", step * 1e3, "ms", step / own_raw, targets.get(perception, ""))

    # --- aggregation, ego maps, shared trajectories
    costs = per_frame_costs("seg_rgbd", episodes=4, steps=60, verbose=False)
    for key, value in costs.items():
        if key in ("render", "projection", "gather"):
            continue
        table.add(f"projection + gather + update, {key}", costs["projection"] + costs["gather"] + value, "ms/frame")
    table.add("ego-map extraction (local + global crops, 64 px)", ego_map_ms(args.steps // 2), "ms")
    shared = shared_ratio("seg_rgbd", episodes=4, steps=60, verbose=False)
    table.add("shared trajectory, all 12 rows vs one row", shared["all"], "ms/step", shared["ratio"], "<= 1.5")

    # --- workers, memory, PPO
    rates, memory = vec_env_rates(2 * args.steps)
    table.add("SubprocVecEnv, 1 env", rates[1], "steps/s", 1.0)
    table.add("SubprocVecEnv, 2 envs", rates[2], "steps/s", rates[2] / rates[1], ">= 1.7")
    table.add("resident memory, SB3 SubprocVecEnv worker (imports torch)", memory, "MB")
    for perception in ("gt", "seg_rgbd"):
        process, per_env = env_memory_mb(perception)
        table.add(f"resident memory, process with one {perception} env", process, "MB", None, "<= 300" if perception == "gt" else "")
        table.add(f"resident memory, each further {perception} env", per_env, "MB")
    from objnav_env.agents.ppo.settings import PPOSettings

    settings = PPOSettings.load(Path("agents/ppo/checkpoints/ppo_gt.json"))
    for n in (1, 2):
        rate = steps_per_second(replace(settings, n_envs=n, n_steps=512 // n, batch_size=256), args.ppo_steps)
        table.add(f"PPO training (shipped settings), {n} env(s)", rate, "steps/s")

    # --- apartment size and resolution
    extremes = apartment_extremes()
    envs = {name: make_env(split=split) for split, name, _ in extremes}
    timings = interleaved_steps(envs, args.steps, {name: episode_index_of(split, name) for split, name, _ in extremes})
    for env in envs.values():
        env.close()
    for _, name, area in extremes:
        step, raw_here = timings[name]
        table.add(f"env.step, gt, {name} ({area:.0f} m2; ratio to its raw render)", step * 1e3, "ms", step / raw_here)
        table.add(f"raw getCameraImage, whole scene, {name}", raw_here * 1e3, "ms")
    (_, small, _), (_, large, _) = extremes
    table.add("env.step largest / smallest apartment", timings[large][0] * 1e3, "ms", timings[large][0] / timings[small][0], "<= 1.2")
    table.add("raw render largest / smallest apartment", timings[large][1] * 1e3, "ms", timings[large][1] / timings[small][1])
    for width, height in ((80, 60), (320, 240), (640, 480)):
        env = make_env(width=width, height=height)
        step, raw_here = interleaved_steps({"env": env}, max(args.steps // 4, 20))["env"]
        env.close()
        table.add(f"env.step, gt, {width}x{height} (ratio to its raw render)", step * 1e3, "ms", step / raw_here)

    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(table.rows, indent=1))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
