"""Run a scene: ``Simulation`` (model, solver, step loop: the one runner every command uses)
and ``run`` on top of it (recorder, progress line, health diagnosis, summary)."""

from __future__ import annotations

import contextlib
import gc
import io
import math
import os
import resource
import shutil
import signal
import sys
import time
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .errors import OutputError, RunStopped, SceneError, require
from .kernels.types import FLUID
from .model import build_model
from .post import write_xdmf
from .recorder import ABANDONED, Recorder, RunLock
from .restart import checked_frame
from .scene import Scene
from .solver import SimulationError, Solver


class Simulation:
    """One scene on one device: its model and solver, compiled and with the step graphs
    captured on construction (``compile_seconds``), and the step loop. ``run``, ``warpsph
    study``, ``warpsph stability`` and ``warpsph bench`` all step through it.

    ``threads``: CPU threads of the pair passes (None: every core, at most one per 4000
    particles; the result is bit-identical for any count). ``use_graph=False`` launches every
    kernel from Python (for verification). ``restart``: a frame as ``recorder.read_frame``
    returns it; the run continues from it exactly as it would have without the interruption.
    """

    def __init__(
        self,
        scene: Scene,
        device: str = "cpu",
        threads: int | None = None,
        use_graph: bool = True,
        restart: dict | None = None,
        model=None,
        announce_phases: bool = False,
        comm=None,
    ):
        """``comm``: the MPI ranks to spread the scene over (``warpsph.distributed``): None
        (default) MPI.COMM_WORLD when ``mpiexec`` started this process with several ranks,
        else one process; False one process always; or an mpi4py communicator."""
        from . import distributed

        self.scene = scene
        self.model = build_model(scene) if model is None else model
        quiet = not announce_phases
        count = f"{self.model.particle_count:,}".replace(",", " ")
        comm = distributed.resolve(comm)
        if comm is not None:
            device = distributed.local_device(device, comm)
            ranks = comm.Get_size()
            with announce(f"decomposing {count} particles over {ranks} ranks ({device})", quiet):
                self.solver = distributed.DistributedSolver(
                    self.model, comm, device, use_graph, restart, threads
                )
            self.compile_seconds = self.solver.compile_seconds
            return
        with announce(f"allocating {count} particles on {device}", quiet):
            self.solver = Solver(
                self.model, device=device, use_graph=use_graph, restart=restart, threads=threads
            )
        with announce("compiling kernels (first run of this feature set only; cached)", quiet):
            self.compile_seconds = self.solver.prepare()

    @property
    def device(self) -> str:
        return self.solver.device

    @property
    def threads(self) -> int:
        return self.solver.threads

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.solver.time

    @property
    def steps(self) -> int:
        """Steps taken since t = 0 (a restart counts those of the run it continues)."""
        return self.solver.steps

    def advance_to(self, t: float) -> None:
        """Step until the simulated time is ``t`` [s] exactly (or the health monitor halts)."""
        self.solver.advance_to(t)

    def step(self, count: int, mark=None) -> None:
        """Take ``count`` steps (replayed graphs; with ``mark(phase)``, plain launches timed per
        phase), then wait for the device."""
        self.solver.step(count, mark)

    def fields(self) -> dict:
        """The latest state as NumPy arrays (cell-sorted order; ``id`` names the particle)."""
        return self.solver.fields()

    def statistics(self) -> dict:
        """max |v|, max density deviation, lost particles, stable dt, ... of the latest step."""
        return self.solver.statistics()

    def failure(self) -> dict | None:
        """What the health monitor stopped the run for (None while it runs)."""
        return self.solver.failure()

    def take_series(self) -> dict:
        """{(group, name): rows} of force and probe series recorded since the last call."""
        return self.solver.take_series()

    def series_columns(self) -> dict:
        return self.solver.series_columns()

    def frame_attrs(self) -> dict:
        """What a frame of the run file records beside the fields (what a restart needs)."""
        return frame_attrs(self.solver)


@dataclass
class RunResult:
    path: str | None
    device: str
    threads: int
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
    stopped_by: str | None = None  # SIGINT or SIGTERM (stopped by a signal), "output error"

    def summary_line(self) -> str:
        return (
            f"{self.particles} particles ({self.fluid_particles} fluid), {self.steps} steps to "
            f"t = {self.final_time:.4g} s in {self.wall_seconds:.2f} s on {self.device}"
            f"{f' ({self.threads} threads)' if self.threads > 1 else ''} "
            f"(+{self.compile_seconds:.1f} s compile): "
            f"{self.particle_steps_per_second:.3g} particle-steps/s"
        )


class Progress:
    """One status line on stderr: simulated time, dt, particle-steps/s and ETA, from the device
    clock after every batch of steps (``Solver.advance_to``: a batch lasts at most 0.5 s), so
    a terminal sees it move at least once a second wherever one step takes less than that; a
    stream that is not a terminal (a batch job's log) gets a line every ``LOG_SECONDS``."""

    TERMINAL_SECONDS = 0.25
    LOG_SECONDS = 10.0

    def __init__(
        self, start_time: float, end_time: float, particles: int, stream=None, enabled=True
    ):
        self.start_time, self.end_time, self.particles = start_time, end_time, particles
        self.stream = sys.stderr if stream is None else stream  # (a RunLog's tee, if installed)
        self.enabled = enabled
        self.start = time.perf_counter()
        self.interactive = enabled and hasattr(stream, "isatty") and stream.isatty()
        self.last_print = -math.inf

    def update(self, t: float, dt: float, steps: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        wait = self.TERMINAL_SECONDS if self.interactive else self.LOG_SECONDS
        if now - self.last_print < wait and t < self.end_time:
            return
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


ANNOUNCE_AFTER = 0.5
"""Seconds a set-up phase runs before ``announce`` says what it is doing."""


@contextlib.contextmanager
def announce(what: str, quiet: bool = False, stream=None):
    """Say ``what`` on stderr if the block takes longer than ``ANNOUNCE_AFTER`` (a timer
    thread), and how long it took once done; nothing for a fast block (a cached compile)."""
    if quiet:
        yield
        return
    import threading

    stream = sys.stderr if stream is None else stream
    start = time.perf_counter()
    shown = threading.Event()

    def tell():
        shown.set()
        stream.write(f"{what} ...\n")
        stream.flush()

    timer = threading.Timer(ANNOUNCE_AFTER, tell)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        if shown.is_set():
            stream.write(f"{what}: done in {time.perf_counter() - start:.1f} s\n")
            stream.flush()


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
    threads: int | None = None,
    quiet: bool = False,
    use_graph: bool = True,
    restart: bool = False,
    metadata: dict | None = None,
    overwrite: bool = False,
    source: str | Path | None = None,
    stop=None,
    force: bool = False,
    log=None,
    comm=None,
) -> RunResult:
    """Run ``scene`` to its end time; with ``out``, write what ``warpsph run`` writes: the run
    file ``out`` (.h5), CSV copies of its force and probe series (``RUN_force.csv``,
    ``RUN_probes.csv``) and the XDMF sidecar ``RUN.xdmf`` (also after a failure or a stop).

    ``device``: cpu, cuda or cuda:N. ``threads``: CPU threads of the pair passes (None: every
    core, at most one per 4000 particles; bit-identical for any count). ``quiet``: no progress
    line. ``use_graph=False``: launch kernels one by one instead of replaying captured graphs.
    ``metadata``: extra attributes of a new run file (e.g. the scenario name).
    ``source``: continue the run file ``source`` from its last complete frame into the new file
    ``out`` (a copy of it, then the continuation; ``source`` is only read). ``restart``: continue
    the run file ``out`` itself, appending to it. Either way ``scene`` is normally the file's own
    scene, possibly with a later end time, and the trajectory is the one an uninterrupted run
    would have followed.
    ``overwrite``: replace an existing run file ``out`` (otherwise a ``SceneError``, raised before
    anything is compiled or written). ``stop``: a callable polled between batches of steps;
    when it returns a signal number the run stops there, records that state as its last frame,
    the summary, CSVs and XDMF, and raises ``RunStopped``. ``force``: run even where the
    estimated output exceeds the free disk space. ``log``: True writes everything the run
    prints to ``RUN.log`` beside ``out`` too (appended; ``warpsph run`` does, and adds the
    report); a ``runlog.RunLog`` already installed is opened there instead. ``comm``: the MPI
    ranks (``Simulation``; under ``mpiexec`` every rank calls ``run`` alike, rank 0 writes
    ``out`` and prints, the others write nothing).
    Raises ``SimulationError`` (after keeping every frame already written) if the run goes
    non-finite or the health monitor stops it, ``OutputError`` if the disk fills (every
    committed frame stays readable).
    """
    from .distributed import resolve

    comm = resolve(comm)
    if comm is not None and comm.Get_rank() != 0:  # an MPI run: rank 0 writes and reports
        out, quiet, log = None, True, None
    appending = restart and source is None
    lock = None
    own_log = None
    if out is not None:
        out = Path(out)
        check_output(out, appending, overwrite)
        lock = RunLock(out).acquire()  # before the file is created, truncated or appended to
        if log is True:
            from .runlog import RunLog

            own_log = log = RunLog().__enter__()
        if log:
            log.open(out)
    try:
        if source is not None:
            source = Path(source)
            require(
                not RunLock(source).held_elsewhere(),
                "restart",
                str(source),
                "a run file no run is writing now (wait for it to finish)",
            )
        with announce("generating particles", quiet):
            model = build_model(scene)
        _warn_dense_output(scene, model)
        frame = None
        if restart or source is not None:
            frame = checked_frame(source if source is not None else out, model)
        if out is not None:
            check_space(out, scene, frame is not None, force)
        simulation = Simulation(
            scene,
            device,
            threads,
            use_graph,
            frame,
            model=model,
            announce_phases=not quiet,
            comm=False if comm is None else comm,
        )
        model = simulation.model
        recorder = None
        try:
            if out is not None:
                if source is not None:
                    copy_run_file(source, out)
                if frame is not None:
                    recorder = Recorder.resume(out)
                else:
                    recorder = Recorder.create(
                        out,
                        scene,
                        simulation.device,
                        model.particle_count,
                        simulation.series_columns(),
                        {"threads": simulation.threads, **(metadata or {})},
                    )
                    write_checked(recorder, simulation)
            return _advance(simulation, recorder, out, quiet, stop)
        finally:
            if recorder is not None:
                _finish_sidecars(recorder, out)
    finally:
        if lock is not None:
            lock.release()
        if own_log is not None:
            own_log.__exit__(None, None, None)


class OutputWarning(UserWarning):
    """An output setting that is legal but costly (frames or samples closer than a step)."""


def _warn_dense_output(scene: Scene, model) -> None:
    """Warn where frames or probe samples come closer than the nominal stable step: every
    output time is hit exactly, so each would cut the step short."""
    c = model.constants
    nominal = min(scene.cfl * c["smoothing_length"] / c["sound_speed"], c["dt_viscous"])
    for name, value in (("output_interval", scene.output_interval),):
        if value < nominal:
            warnings.warn(
                f"{name}={value:g} s is below the stable step ({nominal:.3g} s): the run "
                f"shortens its steps to hit every frame time and writes a frame each step (up "
                f"to {scene.end_time / value:.3g} frames); raise {name}",
                OutputWarning,
                stacklevel=3,
            )


def _finish_sidecars(recorder: Recorder, out: Path) -> None:
    """Close the run file and write its XDMF sidecar; on a full disk these are skipped with a
    warning (the committed frames are what matters, and ``warpsph export --xdmf`` writes the
    sidecar again later)."""
    try:
        if recorder.broken:  # a write failed inside HDF5: its state is not to be trusted
            raise OSError("a frame write failed")
        recorder.close()  # already closed unless the first frame failed
        write_xdmf(out)
    except (OSError, RuntimeError) as error:  # (h5py reports a failed flush as RuntimeError)
        if not recorder.broken:
            recorder.broken = True
            ABANDONED.append(recorder)
        warnings.warn(
            f"out={str(out)!r}: the XDMF sidecar was not written ({error.strerror or error}); "
            f"`warpsph export {out} --xdmf` writes it once there is room",
            OutputWarning,
            stacklevel=2,
        )


def check_output(out: Path, appending: bool, overwrite: bool) -> None:
    """One line, before anything is compiled, for an ``out`` that cannot be written: a folder
    in its place, a parent that is a file or not writable, an existing run file (unless
    ``overwrite`` or appending to it)."""
    require(not out.is_dir(), "out", str(out), "a run file path, not a folder")
    parent = out.parent
    for above in (parent, *parent.parents):
        if above.exists():
            require(above.is_dir(), "out", str(out), f"a path under folders ({above} is a file)")
            break
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise SceneError(
            f"out={str(out)!r}: allowed a folder that can be created ({error.strerror})"
        ) from None
    require(
        os.access(parent, os.W_OK | os.X_OK),
        "out",
        str(out),
        f"a writable folder ({parent} is not writable)",
    )
    if appending:
        require(out.is_file(), "restart", str(out), "an existing run file to append to")
    elif out.exists():
        require(
            overwrite,
            "out",
            str(out),
            "a new run file (this one exists: pass --overwrite to replace it, or choose "
            "another --out)",
        )


FRAME_BYTES_PER_PARTICLE = {2: 44, 3: 56}
"""Bytes a float32 frame stores per particle (x, v, a: dim reals; rho; p float64; id, body
int32), before the checksums; float64 adds 4 dim + 4."""


def frame_bytes(scene: Scene, particles: int) -> int:
    """Bytes one frame of ``scene`` takes on disk (an upper estimate, chunk overhead included)."""
    per = FRAME_BYTES_PER_PARTICLE[scene.dim]
    if scene.precision == "float64":
        per += 4 * (3 * scene.dim + 1)
    return int(1.05 * per * particles) + 16_384


def check_space(out: Path, scene: Scene, continuing: bool, force: bool) -> None:
    """Refuse, with one line, a run whose frames would not fit on the disk (free space and the
    process's file-size limit), before anything is compiled; ``force`` runs it anyway (it then
    stops cleanly when the disk fills)."""
    from .model import estimate_particles

    frames = len(output_times(scene, 0.0)) + 1
    need = frames * frame_bytes(scene, estimate_particles(scene))
    free = shutil.disk_usage(out.parent).free
    limit = _file_size_limit()
    have = min(free, limit)
    if need > have and not force:
        what = "free on the disk" if free <= limit else "allowed per file (ulimit -f)"
        raise SceneError(
            f"output_interval={scene.output_interval!r}: allowed an interval whose frames fit "
            f"({frames} frames need ~{need / 1e9:.3g} GB, {have / 1e9:.3g} GB {what}); raise "
            f"output_interval, free space, or pass --force"
        )


def _file_size_limit() -> float:
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    return math.inf if limit == resource.RLIM_INFINITY else float(limit)


def write_checked(recorder: Recorder, simulation: Simulation) -> None:
    """Write the current state as a frame, unless the disk (or the file-size limit) has no room
    for it: then raise ``OutputError`` before touching the file, so every committed frame stays
    readable. An I/O error during the write also becomes an ``OutputError`` (the frame it
    interrupted is not committed, and readers skip it)."""
    fields = simulation.fields()
    size = sum(values.nbytes for values in fields.values()) + 16_384
    path = recorder.path
    free = shutil.disk_usage(path.parent).free
    room = min(free, _file_size_limit() - path.stat().st_size)
    t = simulation.time
    if room < 2 * size + 1_048_576:
        raise OutputError(
            f"out={str(path)!r}: the disk (or the file-size limit) has no room for frame "
            f"{recorder.frame_count} at t = {t:.6g} s (~{size / 1e6:.3g} MB; "
            f"{max(room, 0) / 1e6:.3g} MB left): the run stopped; frames 0-"
            f"{recorder.frame_count - 1} are complete (continue with --restart after freeing "
            f"space)"
        )
    failure = None
    noise = io.StringIO()  # what h5py prints while the handles of a failed write are freed
    with contextlib.redirect_stderr(noise):
        try:
            recorder.write_frame(simulation.frame_attrs(), fields)
        except (OSError, RuntimeError) as error:  # (h5py: RuntimeError for a failed flush)
            failure = str(error).splitlines()[0]
        if failure is not None:
            gc.collect()  # the failed write's objects die here, inside the redirection
    if failure is None:
        sys.stderr.write(noise.getvalue())  # (nothing, normally)
        return
    recorder.broken = True  # HDF5 failed inside a write: touch the file no more
    ABANDONED.append(recorder)
    raise OutputError(
        f"out={str(path)!r}: writing frame {recorder.frame_count} at t = {t:.6g} s failed "
        f"({failure}); frames 0-{recorder.frame_count - 1} are complete"
    )


CONNECTED_CANDIDATES = 64
"""Fluid particles above c0/10 examined, fastest first, by ``fastest_connected``."""


def fastest_connected(fields: dict, model, limit: float):
    """(|v| [m/s], position [m], neighbour count) of the fastest fluid particle above ``limit``
    that has another particle (fluid or wall) within the support radius 2h, or None where every
    such particle is alone: a droplet in free flight exerts no pressure on anything, so the
    c0 >= 10 |v| rule of weak compressibility does not concern it. The ``CONNECTED_CANDIDATES``
    fastest are examined; beyond that many above ``limit`` the bulk is taken to be fast too."""
    x, v, body = fields["x"], fields["v"], fields["body"]
    speed = np.linalg.norm(v, axis=1)
    above = np.flatnonzero((body == FLUID) & (speed > limit))
    if len(above) == 0:
        return None
    order = above[np.argsort(-speed[above], kind="stable")]
    reach2 = model.constants["support_radius"] ** 2
    for i in order[:CONNECTED_CANDIDATES]:
        neighbours = int(np.count_nonzero(((x - x[i]) ** 2).sum(axis=1) < reach2)) - 1
        if neighbours > 0:
            return float(speed[i]), x[i].tolist(), neighbours
    if len(order) > CONNECTED_CANDIDATES:
        i = order[0]
        return float(speed[i]), x[i].tolist(), -1
    return None


def copy_run_file(source: Path, out: Path) -> None:
    """``out`` as a copy of run file ``source`` (written beside it, then renamed into place)."""
    partial = out.with_name(f".{out.name}.partial")
    shutil.copyfile(source, partial)
    os.replace(partial, out)


def _advance(simulation: Simulation, recorder, out, quiet: bool, stop=None) -> RunResult:
    """Step ``simulation`` through its output times, recording each frame and the series."""
    scene, model = simulation.scene, simulation.model
    progress = Progress(simulation.time, scene.end_time, model.particle_count, enabled=not quiet)
    c0 = model.constants["sound_speed"]
    first_step = simulation.steps
    warned = False
    stopped = None
    ended = None  # why the run ended early, for the summary: a signal's name, "output error"
    start = time.perf_counter()
    try:

        def on_batch(t: float, dt: float) -> None:
            steps = simulation.steps - first_step
            if steps > 0 and t < scene.end_time:  # (the end: the update after the last frame)
                progress.update(t, dt, steps)

        for target in output_times(scene, simulation.time):
            reached = simulation.solver.advance_to(target, stop, on_batch if not quiet else None)
            stats = simulation.statistics()
            if recorder is not None:
                for (group, name), rows in simulation.take_series().items():
                    recorder.append_series(group, name, rows)
            failure = simulation.failure()
            if failure is not None:
                message = diagnosis(failure, scene, model, stats)
                if recorder is not None:
                    state = failure.pop("state")
                    recorder.write_failure({**failure, "message": message}, state)
                raise SimulationError(message)
            if recorder is not None:
                write_checked(recorder, simulation)
            if not reached:
                stopped = stop()
                break
            if not warned and stats["max_speed"] > 0.1 * c0 and simulation.fields() is not None:
                fast = fastest_connected(simulation.fields(), model, 0.1 * c0)
                if fast is not None:  # (spray in free flight alone: no warning)
                    warned = True
                    progress.close()
                    speed, where, neighbours = fast
                    point = ", ".join(f"{c:.4g}" for c in where)
                    who = (
                        f"more than {CONNECTED_CANDIDATES} fluid particles are above it"
                        if neighbours < 0
                        else f"a fluid particle with {neighbours} neighbours within 2h"
                    )
                    print(
                        f"warning: |v| = {speed:.3g} m/s exceeds c0/10 = {0.1 * c0:.3g} m/s at "
                        f"x = ({point}) m ({who}; spray in free flight, with no neighbour, is "
                        f"left out): compressibility errors grow; raise sound_speed or max_speed",
                        file=sys.stderr,
                    )
            progress.update(simulation.time, stats["dt"], simulation.steps - first_step)
    except OutputError:
        ended = "output error"
        raise
    finally:
        progress.close()
        wall = time.perf_counter() - start
        stats = simulation.statistics()
        steps = simulation.steps - first_step
        result = RunResult(
            path=str(out) if out is not None else None,
            device=simulation.device,
            threads=simulation.threads,
            particles=model.particle_count,
            fluid_particles=model.fluid_count,
            steps=steps,
            final_time=simulation.time,
            wall_seconds=wall,
            compile_seconds=simulation.compile_seconds,
            particle_steps_per_second=model.particle_count * steps / wall if wall else 0.0,
            max_speed=stats["max_speed"],
            max_density_deviation=stats["max_density_deviation"],
            lost=stats["lost"],
            stopped_by=ended if stopped is None else signal.Signals(stopped).name,
        )
        if recorder is not None and not recorder.broken:
            try:
                recorder.write_summary(asdict(result))
                recorder.write_csv()
                recorder.close()
            except (OSError, RuntimeError):
                recorder.broken = True  # a full disk: the committed frames are what matters
                ABANDONED.append(recorder)
    if stopped is not None:
        where = f" (the last frame of {out})" if out is not None else ""
        raise RunStopped(
            f"stopped by {signal.Signals(stopped).name} at t = {simulation.time:.6g} s, step "
            f"{simulation.steps}{where}; continue with --restart",
            stopped,
        )
    return result


def diagnosis(failure: dict, scene: Scene, model, stats: dict) -> str:
    """One message for a run the health monitor stopped: where, what, why, and what to change."""
    c0 = model.constants["sound_speed"]
    dx = scene.dx
    where = f"t = {failure['time']:.6g} s, step {failure['step']}"
    who = f"particle id {failure['particle_id']}" if failure["particle_id"] >= 0 else ""
    if "position" in failure:
        who += " at x = (" + ", ".join(f"{v:.4g}" for v in failure["position"]) + ") m"
    value = failure["value"]
    speed = f"max |v| = {stats['max_speed']:.3g} m/s, c0 = {c0:.3g} m/s"
    reason = failure["reason"]
    if reason == "nonfinite":
        text = (
            f"non-finite state ({int(value)} fluid particles; first: {who}; last {speed}): the "
            f"step outran the dynamics: lower cfl (now {scene.cfl}), raise sound_speed, or "
            f"raise q1/q2"
        )
    elif reason == "density":
        rho0 = model.constants["rest_density"]
        tension = "density" in failure and failure["density"] < rho0
        state = failure.get("state")
        crowd = _neighbour_count(failure, state, model) if state is not None else None
        around = "" if crowd is None else f", {crowd} fluid neighbours within 2h"
        head = f"|rho/rho0 - 1| = {value:.3g} at {who} exceeds monitor_density = "
        if tension:
            scheme = scene.formulation
            if scheme.tensile_control.switch and scheme.shifting.active:
                cure = (
                    "the tensile switch and shifting are on already: refine dx (a sheet thinner "
                    "than ~3 dx cannot hold together), or raise monitor_density if the particle "
                    "is spray leaving the flow"
                )
            else:
                cure = (
                    "use --set formulation=delta-plus, or its parts tensile_control=true, "
                    "shifting=2, density_diffusion=0.1"
                )
            remedy = (
                "tension (rho < rho0): the tensile instability of negative pressure (a stretched "
                f"sheet or spray pulled apart), not a soft EOS -- a larger c0 only stiffens the "
                f"tension; {cure}"
            )
        else:
            remedy = (
                "compression (rho > rho0): the EOS is too soft for this flow: raise sound_speed "
                "or max_speed (c0 >= 10 v_max); for an impact also density_diffusion=0.1 "
                "(delta-SPH) or q2 (linear artificial viscosity)"
            )
        text = f"{head}{scene.monitor_density} ({speed}{around}): {remedy}"
    elif reason == "wall_gap":
        text = (
            f"{who} came within {value:.3g} m = {value / dx:.2f} dx of a wall particle away "
            f"from the walls' open ends and edges (monitor_wall_gap = {scene.monitor_wall_gap} "
            f"dx; {speed}): it is going through "
            f"the wall: raise sound_speed, lower cfl, raise q1, or refine dx; if it is in "
            f"tension (p < 0) and pulled onto the wall, --set repulsive_walls=true"
        )
    elif reason == "lost":
        text = (
            f"{int(value)} fluid particles left the domain (more than monitor_lost_fraction = "
            f"{scene.monitor_lost_fraction} of the fluid; {speed}): enlarge the domain or close "
            f"the tank; if they were thrown out, lower cfl or raise q1"
        )
    elif reason == "capacity":
        text = (
            f"the open boundaries needed {int(value)} more particle slots than "
            f"particle_capacity = {model.fluid_count} fluid slots holds: raise "
            f"particle_capacity (--set particle_capacity=N)"
        )
    else:
        acoustic = scene.cfl * model.constants["smoothing_length"] / c0
        nominal = min(acoustic, model.constants["dt_viscous"])
        kind = "C h / c0" if nominal == acoustic else "viscous step"
        text = (
            f"the stable step fell to {value:.3g} s, {value / nominal:.2g} of the nominal "
            f"{kind} = {nominal:.3g} s (monitor_dt_ratio = {scene.monitor_dt_ratio}; {speed}): "
            f"a particle accelerates without bound (a pressure spike or a collapsing pair): "
            f"raise q1/q2, or refine dx"
        )
    return (
        f"{where}: {text}; the frames up to the previous output (the last good state) are kept, "
        f"the state at the failure is in /failure"
    )


def _neighbour_count(failure: dict, state: dict, model) -> int | None:
    """Fluid particles within 2h of the one that tripped the monitor (None if unknown)."""
    if "position" not in failure:
        return None
    x = np.asarray(state["x"], dtype=np.float64)[state["body"] == FLUID]
    r = np.linalg.norm(x - np.asarray(failure["position"]), axis=1)
    return int(np.count_nonzero(r < model.constants["support_radius"])) - 1


def frame_attrs(solver: Solver) -> dict:
    attrs = {
        "time": solver.time,
        "step": solver.steps,
        "dt_stable": solver.stable_dt,
        "next_sample": solver.next_sample,
    }
    if solver.model.features.verlet:  # the length of the last step (what a restart needs)
        attrs["dt_prev"] = solver.dt_prev
    rigid = solver.rigid_state()
    if rigid is not None:  # the floating bodies' state (kernels.types RS_ layout)
        attrs["rigid_state"] = rigid
    counts = solver.open_counts()
    if counts is not None:  # particles in / out through each open boundary (open_boundaries.py)
        attrs["open_counts"] = counts.ravel()
    return attrs
