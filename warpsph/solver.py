"""Solver: device arrays for two states, the captured step graphs and the host-side loop.

A step reads one state and writes the other: the grid sort gathers state A into state B in cell
order, and every later pass of the step works on B. Two graphs are captured, A->B and B->A, and
replayed alternately. dt, the time and the output target live in device arrays, so the graphs
stay valid while dt changes; the host reads them only between batches of replays.

Warp runs a CPU kernel on one thread. With ``threads`` > 1 on the CPU, the three pair passes
(density, wall, interaction) are each launched as that many parts at once from host threads
(Warp releases the GIL while a kernel runs); every particle is still summed by one thread in the
same order, so the result is bit-identical to one thread. Such a step is launched from Python
rather than replayed from a captured CPU graph (a graph replays on one thread).
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import warp as wp

from .errors import SimulationError  # noqa: F401  (re-exported)
from .kernels import step_kernels
from .kernels.common import CHUNK
from .kernels.eos import pressure_host
from .kernels.rigid import rigid_columns, rigid_width
from .kernels.types import (
    CLOCK_SLOTS,
    COUNTER_SLOTS,
    DT,
    DT_PREV,
    DT_STABLE,
    HALO_LEVELS,
    HALO_PASSES,
    HALT_REASONS,
    HALTED,
    NEXT_SAMPLE,
    PARAMS,
    RIGID_STRIDE,
    SAMPLE_ROWS,
    SCRATCH,
    SERIES_ROWS,
    STAT_COUNT,
    STAT_WORST_INDEX,
    STAT_WORST_VALUE,
    STATISTICS,
    STEP,
    TABLES,
    TARGET,
    TIME,
    scalar_types,
    state_fields,
)
from .model import Model
from .motions import Floating

FOLD_SLOTS = 256
"""Reduction slots a GPU folds ``finish``'s slots into before the one-thread clock kernel."""
PARTICLES_PER_THREAD = 4000
"""Below this many particles per core the default is fewer CPU threads: a threaded step is
launched from Python, which costs more than it saves on a small scene (the 4917-particle main
job: 36.6 s on one thread with a CPU graph, 40.7 s on two)."""
FOLD_FACTOR = 32
"""Particles per ``finish`` slot on a GPU, and slots per slot of each fold."""

MODEL_FIELDS = ("plate_normal", "plate_offset")
"""State arrays the model fills by particle id (a plate's frame), not part of the trajectory: a
frame leaves them out; every other state array is what a restart needs."""

SERIES_CAPACITY = 4096
BATCH_SECONDS = 0.5
"""Wall time of one batch of step replays between two host reads of the clock, at most."""
"""Steps between two host reads at most (rows of the on-device force series buffer)."""


def available_cores() -> int:
    """CPU cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


_pools: dict = {}


def _checked_threads(threads):
    if threads is not None and not (isinstance(threads, int) and 1 <= threads <= 256):
        raise ValueError(f"--threads={threads!r}: allowed an integer in [1, 256]")
    return threads


def _pool(workers: int) -> ThreadPoolExecutor:
    if workers not in _pools:
        _pools[workers] = ThreadPoolExecutor(workers, thread_name_prefix="warpsph")
    return _pools[workers]


def resolve_device(name: str | None, option: str = "--device") -> str:
    """'cpu', 'cuda' or 'cuda:N' -> a Warp device name (None: cpu); a ``SceneError`` naming
    ``option`` where it is absent."""
    from .errors import SceneError

    wp.init()
    if name is None:
        name = "cpu"
    if name == "cuda":
        name = "cuda:0"
    available = [str(d) for d in wp.get_devices()]
    if name not in available:
        from ._warp_init import CUDA_DRIVER_MISSING

        why = " (no NVIDIA CUDA driver found)" if CUDA_DRIVER_MISSING and "cuda" in name else ""
        raise SceneError(
            f"{option}={name!r}: allowed {' or '.join(available)} on this machine{why}"
        )
    return name


def check_device(name: str | None, option: str = "--device") -> str:
    """``resolve_device`` as a check before any work (``warpsph study`` checks every variant's)."""
    return resolve_device(name, option)


class Solver:
    """Runs a model on a device. ``use_graph=False`` launches every kernel from Python instead
    (same kernels, same order: for verification)."""

    def __init__(
        self,
        model: Model,
        device: str = "cpu",
        use_graph: bool = True,
        restart: dict | None = None,
        reduction_slots: tuple[int, int] | None = None,
        threads: int | None = None,
    ):
        """``restart``: a frame as written by the recorder (arrays in the solver's order, with
        ``a``, and the attributes ``time``, ``step``, ``dt_stable``): the run continues from it
        exactly as it would have without the interruption. ``reduction_slots`` = (slots, fold
        slots) overrides the device's choice (1 slot on the CPU; n/32 folded into 256 on a GPU):
        for verification, as ``use_graph``. ``threads``: CPU threads of the pair passes (None:
        every core but at least PARTICLES_PER_THREAD particles per thread; 1 on a GPU)."""
        self.reduction_slots = reduction_slots
        self._step_seconds = 0.0  # wall time per replayed step, measured (advance_to)
        self._clock_step = (0.0, 0.0)  # (dt, stable dt) [s] at the last clock read
        self.model = model
        self.device = resolve_device(device)
        threads = _checked_threads(threads)
        if threads is None:
            threads = min(available_cores(), max(1, model.particle_count // PARTICLES_PER_THREAD))
        self.threads = threads if self.device == "cpu" else 1
        self.use_graph = use_graph
        features = model.features
        self.kernels = step_kernels(features)
        n = model.particle_count
        self.particle_count = n
        real, vec = scalar_types(features.dim, features.precision)
        self.real, self.vec = real, vec
        k = self.kernels
        with wp.ScopedDevice(self.device):
            self.params = self._params(k.Params, n)
            self.states = [self._state(k.State, restart), self._state(k.State, None, empty=True)]
            self.tables = self._arrays(k.Tables, TABLES, model.tables)
            self.tables.body_count = len(model.tables["body_force_slot"])
            walls = self.model.wall_edges[self.model.fluid_count :]  # by id - fluid_count
            rigid = {}
            if model.rigid is not None:  # the floating bodies' state: the restart's or t = 0's
                state = restart.get("rigid_state") if restart is not None else None
                rigid["rigid_state"] = model.rigid["state"] if state is None else state
            self.scratch = self._arrays(k.Scratch, SCRATCH, {"wall_edge": walls, **rigid})
            if features.open_boundaries and restart is not None and "open_counts" in restart:
                self._restore_open_counts(restart["open_counts"])
            clock = np.zeros(CLOCK_SLOTS)
            counters = np.zeros(COUNTER_SLOTS, dtype=np.int32)
            if restart is not None:
                clock[TIME] = restart["time"]
                clock[DT_STABLE] = restart["dt_stable"]
                clock[NEXT_SAMPLE] = restart["next_sample"]
                clock[DT_PREV] = restart.get("dt_prev", 0.0)  # (Verlet: 0 restarts with Euler)
                counters[STEP] = restart["step"]
            self.clock = wp.array(clock, dtype=wp.float64)
            self.counters = wp.array(counters, dtype=wp.int32)
            self.stats = wp.zeros(STAT_COUNT, dtype=wp.float64)
        self.key_bits = max(int(self.params.key_count).bit_length(), 1)  # radix sort passes
        self.current = 0  # index of the state holding the latest step
        self.graphs = [None, None]
        self.compile_seconds = 0.0
        self._force_rows, self._sample_rows, self._rigid_rows = [], [], []

    # -- allocation -------------------------------------------------------------------------
    def _params(self, Params, n):
        """The ``Params`` struct from its declaration (``kernels.types.PARAMS``): "model" values
        from ``Model.constants``, "solver" values from the launch layout."""
        block_count = 1 if self.device == "cpu" else max(math.ceil(n / FOLD_FACTOR), 1)
        fold_count = FOLD_SLOTS
        if self.reduction_slots is not None:
            block_count, fold_count = self.reduction_slots
        ids = getattr(self.model, "id_count", n)  # (an MPI rank: the whole run's particles)
        layout = {
            "block_count": block_count,
            "fold_count": fold_count,
            "series_capacity": SERIES_CAPACITY,
            "id_bits": max(int(ids).bit_length(), 1),
            # an MPI rank's pass depths (warpsph.distributed); elsewhere unread
            "halo_levels": getattr(self.model, "halo_levels", (255,) * len(HALO_PASSES)),
        }
        c = self.model.constants
        dim = self.model.features.dim
        p = Params()
        for field in PARAMS:
            value = c[field.name] if field.source == "model" else layout[field.name]
            if field.kind == "vec":
                value = self.vec(*[float(v) for v in value[:dim]])
            elif field.kind == "vec3i":
                value = wp.vec3i(*value)
            elif field.kind == "levels":
                value = HALO_LEVELS(*value)
            setattr(p, field.name, value)
        return p

    def _state(self, State, restart: dict | None, empty: bool = False):
        m = self.model
        s = State()
        n = m.particle_count
        fields = state_fields(m.features)
        initial_values = restart or {
            "x": m.positions,
            "v": m.velocities,
            "rho": m.densities,
            "body": m.bodies,
            "id": np.arange(n, dtype=np.int32),
            **({"zone": m.zones} if m.features.open_boundaries else {}),
        }
        if m.features.one_sided_plates:  # a plate particle's frame: the model's, by id
            ids = np.asarray(initial_values["id"])
            initial_values = {
                "rho_back": initial_values["rho"],  # (a restart's own, where its frame has one)
                **initial_values,
                "plate_normal": m.plate_normals[ids],
                "plate_offset": m.plate_offsets[ids],
            }
        for name, annotation in fields.items():
            dtype = annotation.dtype
            if not empty and name in initial_values:
                data = initial_values[name]
                if len(data) != n:
                    raise ValueError(
                        f"restart: {len(data)} particles in the frame, the scene has {n}"
                    )
                np_dtype = {wp.int32: np.int32, wp.uint8: np.uint8}.get(
                    dtype, wp.dtype_to_numpy(self.real)
                )
                setattr(s, name, wp.array(np.ascontiguousarray(data, dtype=np_dtype), dtype=dtype))
            else:
                setattr(s, name, wp.zeros(n, dtype=dtype))
        return s

    def force_width(self) -> int:
        """Values per recorded body and step: force (dim) and torque (1 in 2D, 3 in 3D)."""
        dim = self.model.features.dim
        return dim + (1 if dim == 2 else 3)

    def array_sizes(self) -> dict:
        """Lengths of the declared arrays (``Field.size`` of ``kernels.types``), by size name."""
        n, p = self.particle_count, self.params
        forces = max(p.force_body_count, 1)
        return {
            "particles": n,
            "2 particles": 2 * n,
            "keys + 1": p.key_count + 1,
            "slots": p.block_count,
            "slots forces": p.block_count * forces,
            "series": SERIES_CAPACITY,
            "series forces width": SERIES_CAPACITY * forces * self.force_width(),
            "series columns": SERIES_CAPACITY * max(p.probe_column_count, 1),
            "bodies": max(len(self.model.tables["body_force_slot"]), 1),
            "probes": max(p.probe_count, 1),
            "wall particles": max(n - self.model.fluid_count, 1),
            "motion rows": max(len(self.model.tables.get("motion_row_time", ())), 1),
            "rigid": max(len(self.model.tables["body_force_slot"]), 1) * RIGID_STRIDE,
            "series rigid width": SERIES_CAPACITY
            * max(len(self.model.tables["body_force_slot"]), 1)
            * rigid_width(self.model.features.dim),
            **self._open_sizes(),
        }

    # -- open boundaries (kernels/open_boundary.py) ---------------------------------------------
    def _open_sizes(self) -> dict:
        boundaries = max(len(self.model.tables.get("open_kind", ())), 1)
        return {"open": boundaries, "open counters": 2 + 2 * boundaries}

    def _launch_open_transfers(self, src):
        """After the drift: zone changes, then new buffer particles in free slots (ranked by
        exclusive scans: the same slots every run)."""
        k, w, n, clock = self.kernels, self.scratch, self.particle_count, self.clock
        wp.launch(k.open_transfer, n, inputs=[src, self.tables, w, self.params, clock])
        wp.utils.array_scan(w.open_request, w.open_request_rank, inclusive=False)
        wp.utils.array_scan(w.open_free, w.open_free_rank, inclusive=False)
        wp.launch(k.open_free_slots, n, inputs=[w, clock])
        wp.launch(k.open_spawn, n, inputs=[src, self.tables, w, self.params, clock])

    def _restore_open_counts(self, counts) -> None:
        """A restart continues the counts of its frame (``open_counts``, in / out per boundary)."""
        from .kernels.types import OPEN_FIRST

        values = self.scratch.open_counts.numpy()
        values[OPEN_FIRST:] = np.asarray(counts, dtype=np.int32).ravel()
        self.scratch.open_counts.assign(values)

    def open_counts(self) -> np.ndarray | None:
        """Particles in and out through each open boundary since the start, (boundaries, 2)
        int: [b, 0] entered the fluid through b, [b, 1] left it (None without them)."""
        if not self.model.features.open_boundaries:
            return None
        from .kernels.types import OPEN_FIRST

        return self.scratch.open_counts.numpy()[OPEN_FIRST:].reshape(-1, 2).copy()

    # -- end open boundaries ---------------------------------------------------------------------

    def _arrays(self, Struct, table, values: dict):
        """A struct of the arrays ``table`` declares (those ``Struct`` holds): from ``values``
        where given (host arrays, converted to the declared type), else zeros."""
        sizes = self.array_sizes()
        real = wp.dtype_to_numpy(self.real)
        out = Struct()
        for field in table:
            if field.name not in Struct.vars:
                continue
            dtype = Struct.vars[field.name].type.dtype
            data = values.get(field.name)
            if data is not None and len(data) > 0:
                kind = {"int32": np.int32, "uint8": np.uint8}.get(field.kind, np.float64)
                if field.kind in ("real", "vec", "moment"):
                    kind = real
                setattr(out, field.name, wp.array(np.asarray(data, dtype=kind), dtype=dtype))
            else:
                setattr(out, field.name, wp.zeros(sizes[field.size], dtype=dtype))
        return out

    # -- the step ---------------------------------------------------------------------------
    def _launch_step(self, src, dst, mark=None):
        """Launch one step; ``mark(phase)``, if given, is called after each phase (the
        benchmark's per-phase timer: it synchronises, so never inside a graph capture)."""
        self._launch_passes(src, dst, mark)
        self._launch_clock(dst, mark)

    def _launch_passes(self, src, dst, mark=None):
        """The step up to its reduction slots: integration, grid, pair passes, the second half
        kick and the slots' fold (what an MPI run reduces over ranks before the clock)."""
        k, p, w, n = self.kernels, self.params, self.scratch, self.particle_count
        clock = self.clock
        mark = mark or (lambda phase: None)
        tables = self.tables
        if k.advance_bodies is not None:  # floating bodies: half kick and drift (rigid.py)
            wp.launch(k.advance_bodies, 1, inputs=[tables, w, p, clock])
        if k.advance is not None:  # (the Verlet scheme steps in finish only)
            wp.launch(k.advance, n, inputs=[src, tables, w, p, clock])
            mark("integration")
        if k.open_transfer is not None:
            self._launch_open_transfers(src)
            mark("open boundaries")
        wp.launch(k.cell_keys, n, inputs=[src, w, p])
        if k.narrow_keys is None:
            wp.utils.radix_sort_pairs(w.sort_keys, w.sort_index, n, end_bit=self.key_bits)
        else:  # an MPI rank: (cell, id) order, whatever order the exchange left
            bits = self.key_bits + int(p.id_bits)
            wp.utils.radix_sort_pairs(w.sort_keys_wide, w.sort_index, n, end_bit=bits)
            wp.launch(k.narrow_keys, n, inputs=[w, p])
        mark("grid: keys and sort")
        wp.launch(k.reorder, n, inputs=[src, dst, w])
        mark("grid: reorder")
        if self.device == "cpu":
            wp.launch(k.cell_ranges, n, inputs=[w, n, p.key_count])
        else:  # counts and a scan: parallel over particles and keys alike
            w.cell_start.zero_()
            wp.launch(k.count_keys, n, inputs=[w])
            wp.utils.array_scan(w.cell_start, w.cell_start, inclusive=False)
        mark("grid: cell table")
        pair_inputs = [dst, tables, w, p, clock, self.counters]  # every pair pass takes these
        if k.open_state is not None:  # the buffers' state from the fluid (open boundaries)
            self._pair_pass(k.open_state, pair_inputs)
            mark("open boundaries")
        if k.density_gradient is not None:  # the Antuono diffusion's <grad rho>
            self._pair_pass(k.density_gradient, pair_inputs)
        if k.fused_pass is None:  # (Verlet: the fused pass after the walls does it)
            self._pair_pass(k.density_pass, pair_inputs)
            wp.launch(k.accept_density, n, inputs=[dst, w, clock])
            mark("density pass")
        if k.wall_state is not None:
            self._pair_pass(k.wall_state, pair_inputs)
            mark("wall pass")
        if k.fused_pass is None:
            self._pair_pass(k.interaction, pair_inputs)
            mark("interaction pass")
            if k.contact is not None:  # floating bodies' penalty contact (contact.py)
                self._pair_pass(k.contact, pair_inputs)
                mark("contact pass")
        else:
            self._pair_pass(k.fused_pass, pair_inputs)
            mark("fused pass")
        wp.launch(k.finish, p.block_count, inputs=[dst, tables, w, p, clock, self.counters])
        count = p.block_count
        while count > p.fold_count:  # a fixed cascade (same launches every step)
            slots = max(p.fold_count, math.ceil(count / FOLD_FACTOR))
            wp.launch(k.fold, slots, inputs=[w, p, clock, count, slots])
            count = slots
        mark("integration")

    def _launch_clock(self, dst, mark=None):
        """The step's end: the clock (dt, time, health monitor, series rows) from the reduction
        slots, then the probes."""
        k, p, w, clock, tables = self.kernels, self.params, self.scratch, self.clock, self.tables
        mark = mark or (lambda phase: None)
        wp.launch(k.advance_clock, 1, inputs=[tables, w, p, clock, self.counters, self.stats])
        mark("dt reduction and clock")
        if k.sample_probes is not None:
            inputs = [dst, tables, w, p, clock, self.counters]
            wp.launch(k.sample_probes, p.probe_count, inputs=inputs)
            wp.launch(k.sample_clock, 1, inputs=[p, clock, self.counters])
            mark("probes")

    def _pair_pass(self, kernel, inputs):
        """Launch a pair pass over every particle: in ``threads`` parts at once on the CPU."""
        n, parts = self.particle_count, self.threads
        if parts == 1:
            wp.launch(kernel, n, inputs=[*inputs, 0, 1], device=self.device)
            return
        size = math.ceil(n / (CHUNK * parts)) * CHUNK
        pending = [
            _pool(parts - 1).submit(
                wp.launch, kernel, size, inputs=[*inputs, part, parts], device=self.device
            )
            for part in range(1, parts)
        ]
        wp.launch(kernel, size, inputs=[*inputs, 0, parts], device=self.device)
        for job in pending:
            job.result()

    def step(self, count: int, mark=None) -> None:
        """Take ``count`` steps towards the scene's end time (replayed graphs; with ``mark``,
        plain launches timed per phase), then wait for the device."""
        with wp.ScopedDevice(self.device):
            end = self.model.end_time
            wp.launch(self.kernels.set_target, 1, inputs=[self.clock, self.counters, end])
            if mark is None:
                self._replay(count)
            else:
                for _ in range(count):
                    src, dst = self.current, 1 - self.current
                    self._launch_step(self.states[src], self.states[dst], mark)
                    self.current = dst
            wp.synchronize_device(self.device)

    def array_bytes(self) -> int:
        """Bytes of every device array the solver holds (two states and the scratch)."""
        total = 0
        for state in self.states:
            total += sum(getattr(state, name).capacity for name in self.kernels.State.vars)
        for group, Struct in (
            (self.tables, self.kernels.Tables),
            (self.scratch, self.kernels.Scratch),
        ):
            total += sum(getattr(group, n).capacity for n in Struct.vars if n != "body_count")
        return total

    def _replay(self, count: int):
        for _ in range(count):
            src, dst = self.current, 1 - self.current
            if self.graphs[src] is not None:
                wp.capture_launch(self.graphs[src])
            else:
                self._launch_step(self.states[src], self.states[dst])
            self.current = dst

    def prepare(self) -> float:
        """Compile the kernels and capture the two step graphs; returns the seconds it took."""
        start = time.perf_counter()
        with wp.ScopedDevice(self.device):
            for module in self.kernels.modules():
                module.load(self.device)
            w = self.scratch
            wp.utils.radix_sort_pairs(
                w.sort_keys, w.sort_index, self.particle_count, end_bit=self.key_bits
            )
            if self.use_graph and self.threads == 1:
                for src in (0, 1):
                    with wp.ScopedCapture(device=self.device) as capture:
                        self._launch_step(self.states[src], self.states[1 - src])
                    self.graphs[src] = capture.graph
        wp.synchronize_device(self.device)
        self.compile_seconds = time.perf_counter() - start
        return self.compile_seconds

    def prepare_distributed(self) -> float:
        """``prepare`` for one rank of an MPI run (``warpsph.distributed``): the step captured
        as two graphs per state, the passes up to the reduction slots and the clock, so that
        the slots can be reduced over ranks in between; returns the seconds it took."""
        start = time.perf_counter()
        with wp.ScopedDevice(self.device):
            for module in self.kernels.modules():
                module.load(self.device)
            w = self.scratch
            wp.utils.radix_sort_pairs(
                w.sort_keys_wide, w.sort_index, self.particle_count, end_bit=self.key_bits
            )
            self.part_graphs = {}
            if self.use_graph and self.threads == 1:
                for src in (0, 1):
                    src_state, dst_state = self.states[src], self.states[1 - src]
                    with wp.ScopedCapture(device=self.device) as capture:
                        self._launch_passes(src_state, dst_state)
                    self.part_graphs[("passes", src)] = capture.graph
                    with wp.ScopedCapture(device=self.device) as capture:
                        self._launch_clock(dst_state)
                    self.part_graphs[("clock", src)] = capture.graph
        wp.synchronize_device(self.device)
        self.compile_seconds = time.perf_counter() - start
        return self.compile_seconds

    def replay_passes(self, src: int) -> None:
        """The step from state ``src`` up to its reduction slots (``prepare_distributed``)."""
        graph = self.part_graphs.get(("passes", src))
        if graph is not None:
            wp.capture_launch(graph)
        else:
            self._launch_passes(self.states[src], self.states[1 - src])

    def replay_clock(self, src: int) -> None:
        """The clock and probes of the step from state ``src`` (``prepare_distributed``)."""
        graph = self.part_graphs.get(("clock", src))
        if graph is not None:
            wp.capture_launch(graph)
        else:
            self._launch_clock(self.states[1 - src])

    def advance_to(self, target: float, should_stop=None, on_batch=None) -> bool:
        """Step until the simulated time equals ``target`` exactly (or the run halts). With
        ``should_stop`` (a callable), also return early, at a step boundary, once it returns
        true (checked after every chunk of steps). ``on_batch(t, dt)``: called after every
        chunk with the device clock's time and step [s] (the progress line). A chunk lasts at
        most ``BATCH_SECONDS`` of wall time (from the last chunk's time per step), so both come
        at least that often where a step is shorter. Returns whether ``target`` was reached.

        The replays of a batch are the steps to the target estimated from dt, plus a few: idle
        ones once the clock is at the target. An idle step re-sorts the state by the cells of
        its current positions (the step moved them after its sort), so it changes the particle
        order and with it the rounding of later sums: how many there are must follow from the
        state alone, never from the machine's speed. So a batch's count is this estimate, and
        the wall-time limit only cuts it into chunks."""
        with wp.ScopedDevice(self.device):
            wp.launch(self.kernels.set_target, 1, inputs=[self.clock, self.counters, float(target)])
            chunk, started = 0, 0.0
            while True:  # one host read of clock and counters per batch of replays
                stop, t = self._read_clock(chunk, started, should_stop, on_batch)
                if stop is not None:
                    return stop
                dt, stable = self._clock_step
                estimate = 1 if dt <= 0.0 else math.ceil(1.05 * (target - t) / max(dt, stable)) + 1
                left = int(min(estimate, SERIES_CAPACITY - 1))
                while left > 0:
                    chunk = left
                    if self._step_seconds > 0.0:
                        chunk = min(left, max(1, int(BATCH_SECONDS / self._step_seconds)))
                    started = time.perf_counter()
                    self._replay(chunk)
                    left -= chunk
                    if left > 0:  # the progress line and a stop between chunks
                        stop, t = self._read_clock(chunk, started, should_stop, on_batch, target)
                        if stop is not None:
                            return stop
                        chunk = 0

    def _read_clock(self, chunk, started, should_stop, on_batch, target=None):
        """Read the clock and counters (waiting for the device), time the last ``chunk``
        replays, drain the series, report progress; (whether the target was reached, or None
        to go on; the time [s])."""
        clock, counters = self.clock.numpy(), self.counters.numpy()
        if chunk:
            self._step_seconds = (time.perf_counter() - started) / chunk
        self._drain_series(counters)
        t, dt, stable = clock[TIME], clock[DT], clock[DT_STABLE]
        self._clock_step = (dt, stable)
        if on_batch is not None:  # (dt is 0 once the target is hit: the stable one)
            on_batch(float(t), float(dt if dt > 0.0 else stable))
        reached = t >= clock[TARGET]
        if counters[HALTED] or (target is None and reached):
            return bool(reached), t
        if should_stop is not None and should_stop():
            return False, t
        return None, t

    def _drain_series(self, counters: np.ndarray) -> None:
        """Copy the on-device force and probe rows to the host and rewind the buffers."""
        m, w = self.model, self.scratch
        force_rows, sample_rows = int(counters[SERIES_ROWS]), int(counters[SAMPLE_ROWS])
        if m.force_bodies and force_rows:
            width = self.force_width()
            # (the rows written only: a slice of the device buffer, then one copy)
            times = w.series_time[:force_rows].numpy().copy()
            values = w.series_force[: force_rows * len(m.force_bodies) * width].numpy()
            self._force_rows.append((times, values.reshape(force_rows, -1, width).copy()))
            if m.rigid is not None:
                bodies, width = len(m.scene.bodies), rigid_width(m.features.dim)
                rows = w.series_rigid[: force_rows * bodies * width].numpy()
                self._rigid_rows.append((times, rows.reshape(force_rows, bodies, width).copy()))
        if m.probes["names"] and sample_rows:
            columns = m.probes["column_count"]
            times = w.sample_time[:sample_rows].numpy().copy()
            values = w.sample_values[: sample_rows * columns].numpy().reshape(sample_rows, -1)
            self._sample_rows.append((times, values.copy()))
        if force_rows or sample_rows:
            counters[SERIES_ROWS] = 0
            counters[SAMPLE_ROWS] = 0
            self.counters.assign(counters)

    def take_series(self) -> dict:
        """{(group, name): rows} recorded since the last call; rows = [t, values...].

        group "force": per recorded body, F (dim) and torque (1 in 2D, 3 in 3D);
        group "probes": per probe, its value columns (``model.probes["columns"]``).
        """
        out = {}
        m = self.model
        if self._force_rows:
            times = np.concatenate([r[0] for r in self._force_rows])
            values = np.concatenate([r[1] for r in self._force_rows])
            for k, name in enumerate(m.force_bodies):
                out[("force", name)] = np.column_stack([times, values[:, k, :]])
        if self._sample_rows:
            times = np.concatenate([r[0] for r in self._sample_rows])
            values = np.concatenate([r[1] for r in self._sample_rows])
            for name, first in zip(m.probes["names"], m.probes["column"]):
                width = len(m.probes["columns"][name])
                out[("probes", name)] = np.column_stack([times, values[:, first : first + width]])
        if self._rigid_rows:
            times = np.concatenate([r[0] for r in self._rigid_rows])
            values = np.concatenate([r[1] for r in self._rigid_rows])
            for k in self.floating_bodies():
                name = m.scene.bodies[k].name
                out[("body", name)] = np.column_stack([times, values[:, k, :]])
        self._force_rows, self._sample_rows, self._rigid_rows = [], [], []
        return out

    def floating_bodies(self) -> list:
        """Indices of the scene's floating bodies."""
        m = self.model
        if m.rigid is None:
            return []
        return [k for k, b in enumerate(m.scene.bodies) if isinstance(b.motion, Floating)]

    def rigid_state(self) -> np.ndarray | None:
        """The floating bodies' device state (``kernels.types`` RS_ layout), None without."""
        if self.model.rigid is None:
            return None
        return self.scratch.rigid_state.numpy().copy()

    def series_columns(self) -> dict:
        """{(group, name): column names} of what ``take_series`` returns."""
        dim = self.model.features.dim
        force = ["t", *("Fx", "Fy", "Fz")[:dim], *(("Mz",) if dim == 2 else ("Mx", "My", "Mz"))]
        out = {("force", name): force for name in self.model.force_bodies}
        body = ["t", *rigid_columns(dim)]
        for k in self.floating_bodies():
            out[("body", self.model.scene.bodies[k].name)] = body
        for name, labels in self.model.probes["columns"].items():
            out[("probes", name)] = ["t", *labels]
        return out

    # -- reading ------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self.clock.numpy()[TIME])

    @property
    def steps(self) -> int:
        return int(self.counters.numpy()[STEP])

    @property
    def next_sample(self) -> float:
        return float(self.clock.numpy()[NEXT_SAMPLE])

    @property
    def stable_dt(self) -> float:
        """The stable step of the latest state (before clamping to an output time) [s]."""
        return float(self.clock.numpy()[DT_STABLE])

    @property
    def dt_prev(self) -> float:
        """The length of the last step taken [s] (the Verlet scheme's dt_{n-1})."""
        return float(self.clock.numpy()[DT_PREV])

    @property
    def halted(self) -> bool:
        return bool(self.counters.numpy()[HALTED])

    def failure(self) -> dict | None:
        """What stopped a halted run (None if running): the monitor's reason, step, time, the
        particle (id, position, velocity, density) and value that tripped it, and the state at
        the failing step ("state", the arrays of ``fields()``; idle steps after the halt only
        copy it, in the same order)."""
        counters, stats = self.counters.numpy(), self.stats.numpy()
        reason = int(counters[HALTED])
        if reason == 0:
            return None
        state = self.fields()
        out = {
            "reason": HALT_REASONS[reason],
            "step": int(counters[STEP]),
            "time": float(self.clock.numpy()[TIME]),
            "value": float(stats[STAT_WORST_VALUE]),
            "particle_id": -1,
            "state": state,
        }
        index = int(stats[STAT_WORST_INDEX])
        if index >= 0:
            out["particle_id"] = int(state["id"][index])
            for name, key in (("x", "position"), ("v", "velocity"), ("rho", "density")):
                value = state[name][index]
                out[key] = value.tolist() if hasattr(value, "tolist") else float(value)
        return out

    def statistics(self) -> dict:
        s = self.stats.numpy()
        clock = self.clock.numpy()
        out = {name: kind(s[slot]) for name, (slot, kind) in STATISTICS.items()}
        out["dt"] = float(clock[DT_STABLE])  # the stable step of the latest state [s]
        return out

    def fields(self) -> dict:
        """The latest state as NumPy arrays, with pressure p [Pa].

        Arrays are in the solver's (cell-sorted) order, so that a restart from them replays the
        same summation order; ``id`` maps them to particles.
        """
        s = self.states[self.current]
        names = [name for name in self.kernels.State.vars if name not in MODEL_FIELDS]
        out = {name: getattr(s, name).numpy() for name in names}
        c = self.model.constants
        out["p"] = pressure_host(
            out["rho"].astype(np.float64),
            c["rest_density"],
            c["eos_stiffness"],
            c["eos_gamma"],
            c["eos_background"],
        )
        return out
