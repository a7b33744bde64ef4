"""Simulator benchmarks: speed of an oracle episode, control-loop overhead, render time.

Run ``python -m hammr.sim.bench [--episodes N] [--seed S] [--frames F] [--json PATH]``. It
prints a table of:

* wall seconds per simulated second of oracle PickAndLift episodes without rendering (the
  task's own script, run by :mod:`hammr.sim.oracle`; loading excluded, its cost shown apart);
* the control loop's cost (IK, min-jerk paths, grasp checks) as a ratio to plain ``mj_step``
  over the same number of physics steps of the same model;
* milliseconds per 640 x 480 front-camera RGB + depth frame, and per full observation (RGB,
  depth, point cloud) with and without the robot mask (a segmentation render).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Sequence

import mujoco

from hammr.sim.backend import MujocoBackend
from hammr.sim.oracle import solve

__all__ = ["bench_episodes", "bench_render", "main"]


def bench_episodes(episodes: int, seed: int) -> dict[str, float | str]:
    """Run ``episodes`` oracle PickAndLift episodes without rendering; timing figures."""
    backend = MujocoBackend(render=False)
    wall, sim, load, steps, successes = [], [], [], 0, 0
    for episode in range(episodes):
        t0 = time.perf_counter()
        backend.load_task("pick_and_lift", seed=seed + episode)
        t1 = time.perf_counter()
        start_time = backend.data.time
        ok, _, _ = solve(backend)
        t2 = time.perf_counter()
        successes += int(ok)
        load.append(t1 - t0)
        wall.append(t2 - t1)
        sim.append(backend.data.time - start_time)
        steps += round((backend.data.time - start_time) / backend.model.opt.timestep)

    # plain mj_step over as many steps, same model, arm servos holding still
    model = backend.model
    data = mujoco.MjData(model)
    data.qpos[:] = backend.data.qpos
    data.ctrl[:] = backend.data.ctrl
    t0 = time.perf_counter()
    mujoco.mj_step(model, data, nstep=steps)
    plain = time.perf_counter() - t0
    return {
        "episodes": episodes,
        "successes": successes,
        "solver": "hammr.sim.oracle",
        "sim_seconds": sum(sim),
        "wall_seconds": sum(wall),
        "wall_per_sim_second": sum(wall) / sum(sim),
        "real_time_factor": sum(sim) / sum(wall),
        "load_seconds_mean": statistics.fmean(load),
        "physics_steps": steps,
        "plain_mj_step_seconds": plain,
        "mj_step_us": plain / steps * 1e6,
        "control_loop_ratio": sum(wall) / plain,
    }


def bench_render(frames: int, seed: int, width: int = 640, height: int = 480) -> dict[str, float]:
    """Milliseconds per front-camera RGB + depth frame and per full observation, with and
    without the robot mask (medians over ``frames`` frames, interleaved)."""
    backend = MujocoBackend(width=width, height=height)
    backend.load_task("pick_and_lift", seed=seed)
    rig = backend.camera_rig
    data = backend.data
    rig.observe("front", data)  # warm up the context
    rgb_depth, observation, unmasked = [], [], []
    for _ in range(frames):
        t0 = time.perf_counter()
        rig.rgb("front", data)
        rig.depth("front", data)
        rig.forget()  # time drawing each frame, not handing out the unchanged scene's last
        t1 = time.perf_counter()
        backend.get_camera_observation("front")
        rig.forget()
        t2 = time.perf_counter()
        rig.observe("front", data, mask=False)
        t3 = time.perf_counter()
        rgb_depth.append(t1 - t0)
        observation.append(t2 - t1)
        unmasked.append(t3 - t2)
    backend.close()
    return {
        "frames": frames,
        "width": width,
        "height": height,
        "rgb_depth_ms": statistics.median(rgb_depth) * 1e3,
        "observation_ms": statistics.median(observation) * 1e3,
        "observation_no_mask_ms": statistics.median(unmasked) * 1e3,
    }


def _table(episodes: dict[str, float | str], render: dict[str, float]) -> str:
    rows = [
        ("oracle PickAndLift episodes", f"{episodes['episodes']} ({episodes['successes']} solved)"),
        ("solver", str(episodes["solver"])),
        ("simulated seconds", f"{episodes['sim_seconds']:.1f}"),
        ("wall seconds (no rendering)", f"{episodes['wall_seconds']:.2f}"),
        ("wall s per simulated s", f"{episodes['wall_per_sim_second']:.4f}"),
        ("faster than real time", f"{episodes['real_time_factor']:.1f}x"),
        ("load_task, mean s", f"{episodes['load_seconds_mean']:.3f}"),
        ("plain mj_step, us per step", f"{episodes['mj_step_us']:.1f}"),
        ("control loop / plain mj_step", f"{episodes['control_loop_ratio']:.2f}"),
        (f"RGB + depth {render['width']}x{render['height']}, ms", f"{render['rgb_depth_ms']:.1f}"),
        ("observation (+ point cloud, mask), ms", f"{render['observation_ms']:.1f}"),
        ("observation without robot mask, ms", f"{render['observation_no_mask_ms']:.1f}"),
    ]
    width = max(len(name) for name, _ in rows)
    return "\n".join(f"{name:<{width}}  {value}" for name, value in rows)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hammr.sim.bench", description=__doc__)
    parser.add_argument("--episodes", type=int, default=5, help="PickAndLift episodes (5)")
    parser.add_argument("--seed", type=int, default=0, help="first layout seed (0)")
    parser.add_argument("--frames", type=int, default=20, help="frames to render (20)")
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.frames < 1:
        parser.error("--episodes and --frames must be at least 1")
    episodes = bench_episodes(args.episodes, args.seed)
    render = bench_render(args.frames, args.seed)
    print(_table(episodes, render))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"episodes": episodes, "render": render}, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
