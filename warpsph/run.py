"""Run a scene: model, solver, recorder, progress line and summary."""

from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from .model import build_model
from .recorder import Recorder, read_frame
from .scene import Scene
from .solver import SimulationError, Solver


@dataclass
class RunResult:
    path: str | None
    device: str
    particles: int
    fluid_particles: int
    steps: int
    final_time: float
    wall_seconds: float
    compile_seconds: float
    particle_steps_per_second: float
    max_speed: float
    max_density_deviation: float
    lost: int

    def summary_line(self) -> str:
        return (
            f"{self.particles} particles ({self.fluid_particles} fluid), {self.steps} steps to "
            f"t = {self.final_time:.4g} s in {self.wall_seconds:.2f} s on {self.device} "
            f"(+{self.compile_seconds:.1f} s compile): "
            f"{self.particle_steps_per_second:.3g} particle-steps/s"
        )


class Progress:
    """One status line on stderr: simulated time, dt, particle-steps/s and ETA."""

    def __init__(
        self, start_time: float, end_time: float, particles: int, stream=sys.stderr, enabled=True
    ):
        self.start_time, self.end_time, self.particles = start_time, end_time, particles
        self.stream, self.enabled = stream, enabled
        self.start = time.perf_counter()
        self.interactive = enabled and hasattr(stream, "isatty") and stream.isatty()
        self.last_print = -math.inf

    def update(self, t: float, dt: float, steps: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not self.interactive and now - self.last_print < 10.0 and t < self.end_time:
            return  # a log file gets a line every 10 s, a terminal every frame
        self.last_print = now
        elapsed = now - self.start
        rate = self.particles * steps / elapsed if elapsed > 0 else 0.0
        fraction = (t - self.start_time) / (self.end_time - self.start_time)
        fraction = min(max(fraction, 0.0), 1.0)
        eta = elapsed * (1.0 - fraction) / fraction if fraction > 0 else math.inf
        bar = "#" * int(20 * fraction)
        eta_text = time.strftime("%H:%M:%S", time.gmtime(eta)) if math.isfinite(eta) else "--:--:--"
        line = (
            f"[{bar:<20}] t={t:.4f}/{self.end_time:.4g} s  dt={dt:.2e} s  "
            f"{rate:.3g} p-steps/s  ETA {eta_text}"
        )
        self.stream.write(("\r" + line + " ") if self.interactive else line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.interactive:
            self.stream.write("\n")
            self.stream.flush()


def output_times(scene: Scene, start: float = 0.0) -> list:
    """Frame times after ``start``: every output_interval, the end time and the snapshot times."""
    count = max(1, math.ceil(scene.end_time / scene.output_interval - 1e-9))
    times = [min((k + 1) * scene.output_interval, scene.end_time) for k in range(count)]
    times = sorted(set(times) | {float(t) for t in scene.snapshot_times})
    merged = []
    for t in times:  # drop near-duplicates (a snapshot within 1 us of a regular frame)
        if not merged or t - merged[-1] > 1e-6:
            merged.append(t)
    return [t for t in merged if t > start + 1e-12]


def run(
    scene: Scene,
    out: str | Path | None = None,
    device: str = "cpu",
    quiet: bool = False,
    use_graph: bool = True,
    restart: bool = False,
    metadata: dict | None = None,
) -> RunResult:
    """Run ``scene`` to its end time, writing the run file ``out`` (.h5) if given.

    ``metadata``: extra attributes of a new run file (e.g. the scenario name).
    ``restart``: continue the run file ``out`` from its last frame (``scene`` is then normally
    the file's own scene, possibly with a later end time); frames and series are appended and
    the trajectory is the one an uninterrupted run would have followed.
    Raises ``SimulationError`` (after keeping every frame already written) if the run goes
    non-finite.
    """
    model = build_model(scene)
    frame = read_frame(out) if restart else None
    solver = Solver(model, device=device, use_graph=use_graph, restart=frame)
    compile_seconds = solver.prepare()
    recorder = None
    if out is not None:
        if restart:
            recorder = Recorder.resume(out)
        else:
            Path(out).parent.mkdir(parents=True, exist_ok=True)
            recorder = Recorder.create(
                out,
                scene,
                solver.device,
                model.particle_count,
                solver.series_columns(),
                metadata or {},
            )
            recorder.write_frame(frame_attrs(solver), solver.fields())
    progress = Progress(solver.time, scene.end_time, model.particle_count, enabled=not quiet)
    c0 = model.constants["sound_speed"]
    first_step = solver.steps
    warned = False
    start = time.perf_counter()
    try:
        for target in output_times(scene, solver.time):
            solver.advance_to(target)
            stats = solver.statistics()
            if recorder is not None:
                for (group, name), rows in solver.take_series().items():
                    recorder.append_series(group, name, rows)
            if solver.halted:
                raise SimulationError(
                    f"non-finite state at t = {solver.time:.6g} s, step {solver.steps} "
                    f"({stats['nonfinite']} fluid particles; last max |v| = "
                    f"{stats['max_speed']:.3g} m/s, c0 = {c0:.3g} m/s): lower cfl (now "
                    f"{scene.cfl}), raise sound_speed, or raise q1/q2; frames up to the previous "
                    f"output are kept"
                )
            if recorder is not None:
                recorder.write_frame(frame_attrs(solver), solver.fields())
            if not warned and stats["max_speed"] > 0.1 * c0:
                warned = True
                progress.close()
                print(
                    f"warning: max |v| = {stats['max_speed']:.3g} m/s exceeds c0/10 = "
                    f"{0.1 * c0:.3g} m/s: compressibility errors grow; raise sound_speed or "
                    f"max_speed",
                    file=sys.stderr,
                )
            progress.update(solver.time, stats["dt"], solver.steps - first_step)
    finally:
        progress.close()
        wall = time.perf_counter() - start
        stats = solver.statistics()
        steps = solver.steps - first_step
        result = RunResult(
            path=str(out) if out is not None else None,
            device=solver.device,
            particles=model.particle_count,
            fluid_particles=model.fluid_count,
            steps=steps,
            final_time=solver.time,
            wall_seconds=wall,
            compile_seconds=compile_seconds,
            particle_steps_per_second=model.particle_count * steps / wall if wall else 0.0,
            max_speed=stats["max_speed"],
            max_density_deviation=stats["max_density_deviation"],
            lost=stats["lost"],
        )
        if recorder is not None:
            recorder.write_summary(asdict(result))
            recorder.write_csv()
            recorder.close()
    return result


def frame_attrs(solver: Solver) -> dict:
    return {
        "time": solver.time,
        "step": solver.steps,
        "dt_stable": solver.stable_dt,
        "next_sample": solver.next_sample,
    }
