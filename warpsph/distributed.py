"""Domain decomposition over MPI ranks (mpi4py; ``pip install -e ".[mpi]"``).

``mpiexec -n N warpsph run SCENARIO ...`` (or ``warpsph run SCENARIO --ranks N``, which starts
that) cuts the domain into N slabs along the longest axis of the particles' box, balanced by
fluid-particle count at the start and then by measured cost (below), each rank stepping its
slab on its own device (``cpu``, or ``cuda:<local rank>`` for ``--device cuda``).

**Deep halo, one exchange per step.** Each rank holds the particles it owns (those in its slab)
and copies of every other rank's particles within H of its slab,

  H = (P + 0.25) 2h,   P = the pair passes of a step (density, wall state, interaction, ...;
                       one more with probes, which read the state within 2h of their point),

so that the chain of pair passes of one step (a wall state reads the fluid within 2h, the
interaction reads the wall states within 2h, ...) never reaches past the copies (0.25 x 2h: the
drift of a step, at most C h |v| / c0, far less): every owned particle's step is the step it
would take with all particles present. A copy L support radii beyond the slab
(``State.halo`` = L + 1) runs only the passes whose results are read that deep: a pass followed
by r others (one more with probes) runs on L <= r (``halo_levels``, ``Params.halo_levels``), so
the interaction runs on the owned particles and the copies within the drift margin, the
density pass on the copies within (P - 1) 2h, and the deepest layer is only read. Copies are
left out of the statistics, lost counts and structure forces (``kernels.types`` State field
``halo``, feature ``distributed``). Per step, on every rank:

1. the step up to its reduction slots (``Solver._launch_passes``: one captured graph);
2. the slots reduced over ranks (min stable step, max |v|, max density deviation, the min wall
   gap; non-finite and lost counts, structure forces and torques summed in rank order) and
   written back (one transfer each way: ``reduce.read_slots`` / ``write_slots``), so the
   clock (dt, time, health monitor), the force series and the floating bodies' motion are the
   same on every rank;
3. the clock and the probes (``Solver._launch_clock``: a second graph);
4. the exchange: owned particles that left the slab go to their new owner, every rank receives
   fresh copies of its halo (MPI ``alltoall``) into the slots of the old copies (in place: only
   the halo's bytes move). On the CPU the plan and the moves work on the arrays' own memory
   (numpy views); on a GPU a kernel classifies every slot and a scan compacts the ones that
   take part, so only their flags and the rows sent and received cross the host link
   (``kernels.exchange``; ``device_exchange``).

The grid sort of a rank keys each particle by (cell, id) (``Scratch.sort_keys_wide``), so
every cell's particles are in id order whatever the slots: the pair sums run in the same order
on any rank count, and an owned particle's state is bit-identical to the one-rank run of the
same path (the force sums differ in rounding: partial sums per rank). The plain solver's
stable sort keeps the previous step's order instead: it agrees with this path to round-off.

The slabs are re-balanced by measured cost (``_maybe_rebalance``: each rank's compute time
spread over its particles) when the slowest rank's time exceeds the mean by more than
``rebalance_tolerance`` (10 %), checked after 20, 50 and 100 steps (the first five not
timed) and then every ``rebalance_interval`` (200), each time moving the cuts half way to the
balanced ones (timings are noisy: a damped move does not oscillate); a rank whose particles
outgrow its arrays re-allocates them (capacity 1.1 x what it holds). Output: at each frame time
the ranks gather their owned particles to rank 0 (ordered by id), which writes the one run file
with the serial recorder (h5py's MPI driver needs a parallel HDF5 build, which no PyPI wheel
of h5py has: a frame is 44-56 bytes a particle, and gathering it costs one message per rank per
frame, measured in docs/performance.md). Each probe is read from the rank whose slab holds its
point. Not distributed (refused with one line): open boundaries (their free slots and new ids
are one rank's).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time

import numpy as np
import warp as wp

from .kernels.types import DT_STABLE, HALTED, LOST, TARGET, TIME

RANK_VARIABLES = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS")
"""Environment variables an MPI launcher (MPICH's hydra, Open MPI, PMIx) sets: their presence
means the process was started by ``mpiexec``."""

DEFAULT_REBALANCE_TOLERANCE = 0.1
REBALANCE_DAMPING = 0.5  # the fraction of the way to the balanced cuts a re-balance moves
DEFAULT_REBALANCE_INTERVAL = 200
HISTOGRAM_BINS = 4096
TIMING_START = 5  # the step from which the load is timed
FIRST_REBALANCES = (20, 50, 100)  # the early checks (then every rebalance_interval)
CAPACITY_MARGIN = 1.1
DRIFT_MARGIN = 0.25  # the halo's allowance for a step's drift, in support radii (module doc)
FREE_SLOT = 255  # State.halo of a free slot (body LOST: no pass runs on it)
PROGRESS_SECONDS = 0.5


def launched_by_mpiexec() -> bool:
    """Whether this process runs under ``mpiexec`` with more than one rank."""
    for name in RANK_VARIABLES:
        value = os.environ.get(name)
        if value is not None:
            try:
                return int(value) > 1
            except ValueError:
                return True
    return False


def world():
    """MPI.COMM_WORLD when started by ``mpiexec`` with several ranks, else None (mpi4py is
    imported only then: a plain run never initialises MPI)."""
    if not launched_by_mpiexec():
        return None
    try:
        from mpi4py import MPI
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise ImportError(
            "mpiexec started warpsph but mpi4py is not installed: pip install -e '.[mpi]'"
        ) from error
    comm = MPI.COMM_WORLD
    return comm if comm.Get_size() > 1 else None


def resolve(comm):
    """The communicator a run uses: ``None`` = ``world()`` (MPI when mpiexec started several
    ranks), ``False`` = none (one process, whatever started it), else ``comm`` itself."""
    if comm is None:
        return world()
    if comm is False:
        return None
    return comm


def rank() -> int:
    """This process's MPI rank (0 outside MPI)."""
    comm = world()
    return 0 if comm is None else comm.Get_rank()


def local_device(device: str, comm) -> str:
    """``cuda`` (or ``cuda:0``) on rank r: ``cuda:<local rank mod GPUs>``; ``cpu`` stays."""
    if not device.startswith("cuda"):
        return device
    local = comm.Split_type(_shared_type()).Get_rank()
    count = max(wp.get_cuda_device_count(), 1)
    return f"cuda:{local % count}"


def _shared_type():
    from mpi4py import MPI

    return MPI.COMM_TYPE_SHARED


def pass_sequence(kernels) -> list:
    """The pair passes of one step in launch order (``Solver._launch_passes``): each may read
    what the ones before it wrote at its neighbours, so their count P sets the halo's depth."""
    fused = kernels.fused_pass is not None
    names = ["density_gradient"] + ([] if fused else ["density_pass"]) + ["wall_state"]
    names += ["fused_pass"] if fused else ["interaction", "contact"]
    return [name for name in names if getattr(kernels, name) is not None]


def halo_levels(kernels) -> tuple:
    """``Params.halo_levels``: per pass of ``kernels.types.HALO_PASSES``, the largest
    ``State.halo`` (copy level L + 1) it runs on. A pass followed by r others (one more for the
    probes, which read the step's end state) is read, through that chain, up to r support
    radii beyond the slab (+ the drift margin): it runs on levels L <= r."""
    from .kernels.types import HALO_PASSES

    sequence = pass_sequence(kernels)
    probes = int(kernels.sample_probes is not None)
    after = {name: len(sequence) - 1 - k + probes for k, name in enumerate(sequence)}
    after["finish"] = probes
    return tuple(after.get(name, -1) + 1 for name in HALO_PASSES)


@dataclasses.dataclass
class Slabs:
    """Cuts along ``axis``: rank r owns lo <= x[axis] < hi with (lo, hi) = cuts[r], cuts[r+1]
    (the outer cuts are -inf and +inf, or the domain's ends on a periodic axis)."""

    axis: int
    cuts: np.ndarray  # (ranks + 1,) [m]
    halo: float  # [m]
    period: float  # the domain's length along axis if periodic there, else 0 [m]

    def owner(self, c: np.ndarray) -> np.ndarray:
        """The rank that owns each coordinate."""
        inner = self.cuts[1:-1]
        return np.searchsorted(inner, c, side="right").astype(np.int64)

    support: float = 0.0  # 2h [m] (the copies' levels)
    margin: float = 0.0  # the drift allowance of a level [m]

    def gap(self, c: np.ndarray, q: int) -> np.ndarray:
        """Each coordinate's distance from rank q's slab (0 inside; periodic images too) [m]."""
        lo, hi = self.cuts[q], self.cuts[q + 1]
        gap = np.maximum(np.maximum(lo - c, c - hi), 0.0)
        if self.period > 0.0:
            for shift in (-self.period, self.period):
                s = c + shift
                gap = np.minimum(gap, np.maximum(np.maximum(lo - s, s - hi), 0.0))
        return gap

    def near(self, c: np.ndarray, q: int) -> np.ndarray:
        """Whether each coordinate lies in rank q's slab or within ``halo`` of it."""
        return self.gap(c, q) < self.halo

    def halo_flags(self, c: np.ndarray, q: int) -> np.ndarray:
        """``State.halo`` of copies at ``c`` on rank q: L + 1, L = 0 within the margin of the
        slab, else the support radii beyond it, ceil((gap - margin) / 2h)."""
        beyond = np.maximum(self.gap(c, q) - self.margin, 0.0)
        level = np.ceil(beyond / self.support) if self.support > 0.0 else 0.0 * beyond
        return np.minimum(level + 1.0, 254.0).astype(np.uint8)


def balanced_cuts(c: np.ndarray, ranks: int, lo: float, hi: float, periodic: bool) -> np.ndarray:
    """Cuts at the quantiles of the coordinates ``c`` (equal counts per slab)."""
    inner = (
        np.quantile(c, np.arange(1, ranks) / ranks)
        if len(c)
        else np.linspace(lo, hi, ranks + 1)[1:-1]
    )
    ends = (lo, hi) if periodic else (-np.inf, np.inf)
    return np.concatenate([[ends[0]], np.asarray(inner, dtype=np.float64), [ends[1]]])


class _LocalModel:
    """The global model seen with another particle count (a rank's capacity) and the
    ``distributed`` feature: every table (by id) and constant is the global one."""

    def __init__(self, model, capacity: int, features, halo_levels: tuple):
        self._model = model
        self.particle_count = capacity
        self.id_count = model.particle_count  # (the sort key's id bits)
        self.halo_levels = halo_levels
        self.features = features

    def __getattr__(self, name):
        return getattr(self._model, name)


class DistributedSolver:
    """One rank's part of an MPI run; the interface of ``Solver`` that ``runner`` uses
    (``advance_to``, ``fields``, ``take_series``, ``statistics``, ``failure``, the clock's
    properties), every call collective (every rank makes it, in the same order).

    ``restart``: a frame (global arrays, any order) as for ``Solver``. ``comm``: the ranks
    (mpi4py communicator; ``COMM_SELF`` runs the same path on one rank, the reference of the
    bit-identity test)."""

    def __init__(
        self,
        model,
        comm,
        device: str = "cpu",
        use_graph: bool = True,
        restart: dict | None = None,
        threads: int | None = None,
        rebalance_tolerance: float = DEFAULT_REBALANCE_TOLERANCE,
        rebalance_interval: int = DEFAULT_REBALANCE_INTERVAL,
        device_exchange: bool | None = None,
    ):
        from .scene import SceneError

        if model.features.open_boundaries:
            raise SceneError(
                "ranks: open boundaries (Inlet/Outlet) do not run over MPI ranks yet; allowed: "
                "1 rank for a scene with open boundaries"
            )
        self.comm = comm
        self.rank, self.size = comm.Get_rank(), comm.Get_size()
        self.model = model
        self.global_count = model.particle_count
        self.features = dataclasses.replace(model.features, distributed=True)
        self.device_name = device
        self.use_graph = use_graph
        if threads is None and device == "cpu" and self.size > 1:  # the node's cores, shared
            from .solver import available_cores

            sharing = comm.Split_type(_shared_type()).Get_size()
            threads = max(1, available_cores() // sharing)
        self.threads_wanted = threads
        self.rebalance_tolerance = rebalance_tolerance
        self.rebalance_interval = rebalance_interval
        # the exchange's row moves on the device (a GPU: only the axis coordinate, halo and body
        # flags and the moved rows cross the host link) or in place on host views (the CPU)
        self.device_exchange = (
            not device.startswith("cpu") if device_exchange is None else device_exchange
        )
        self.link_bytes = 0  # bytes moved between the device and the host by exchanges
        self.exchange_seconds = 0.0  # host time in exchanges and reductions [s]
        self.step_seconds = 0.0  # time in the step's graphs [s]
        self.exchanged_particles = 0  # copies and migrants received, summed over steps
        self.local_steps = 0
        self.migrated = 0  # particles received to own (they crossed a cut)
        self.rebalances = 0
        self._balanced_at = 0.0  # step_seconds at the last balance check
        self._steps_at_reset = 0
        self.gathers = 0  # frames gathered to rank 0
        self.gather_seconds = 0.0  # their wall time on this rank [s]
        self.reallocations = 0
        frame = restart if restart is not None else self._initial_frame()
        x = np.asarray(frame["x"], dtype=np.float64)
        body = np.asarray(frame["body"])
        lo, hi = model.domain_lo, model.domain_hi
        alive = body != LOST
        extent = x[alive].max(axis=0) - x[alive].min(axis=0)
        axis = int(np.argmax(extent))
        periodic = bool(model.features.periodic[axis]) if model.features.periodic else False
        fluid = body == -1  # FLUID: the first guess of the cost (then measured, rebalancing)
        cuts = balanced_cuts(x[fluid, axis], self.size, float(lo[axis]), float(hi[axis]), periodic)
        from .kernels import step_kernels

        kernels = step_kernels(self.features)
        passes = len(pass_sequence(kernels)) + (kernels.sample_probes is not None)
        support = float(model.constants["support_radius"])
        self.halo_levels = halo_levels(kernels)
        self.slabs = Slabs(
            axis,
            cuts,
            (passes + DRIFT_MARGIN) * support,
            float(hi[axis] - lo[axis]) if periodic else 0.0,
            support,
            DRIFT_MARGIN * support,
        )
        self.frame_attributes = {
            name: frame[name]
            for name in ("time", "step", "dt_stable", "next_sample", "dt_prev", "rigid_state")
            if name in frame
        }
        local = self._select(frame)
        self.solver = None
        self._series = {"force": [], "body": [], "probes": []}
        self._allocate(local, self.frame_attributes)
        self._fields = None
        self._failure = None
        self._pending_series = {}
        self._gather()  # (the first frame: what the run file starts with)

    # -- set-up ---------------------------------------------------------------------------------
    def _initial_frame(self) -> dict:
        m = self.model
        n = m.particle_count
        frame = {
            "x": m.positions,
            "v": m.velocities,
            "rho": m.densities,
            "body": m.bodies,
            "id": np.arange(n, dtype=np.int32),
            "a": np.zeros_like(m.positions),
            "time": 0.0,
            "step": 0,
            "dt_stable": 0.0,
            "next_sample": 0.0,
        }
        if m.rigid is not None:
            frame["rigid_state"] = m.rigid["state"]
        return frame

    def _select(self, frame: dict) -> dict:
        """This rank's owned particles and halo copies from a global frame."""
        from .kernels.types import state_fields

        fields = {k: v for k, v in state_fields(self.features).items() if k != "halo"}
        n = len(frame["id"])
        dim = self.model.features.dim
        arrays = {}
        for name, annotation in fields.items():
            if name in frame:
                arrays[name] = np.asarray(frame[name])
            elif name == "rho_back":
                arrays[name] = np.asarray(frame["rho"])
            else:  # (plate frames: the solver takes them from the model by id)
                vector = wp.types.type_size(annotation.dtype) > 1
                arrays[name] = np.zeros((n, dim) if vector else (n,))
        c = np.asarray(frame["x"], dtype=np.float64)[:, self.slabs.axis]
        alive = np.asarray(frame["body"]) != LOST
        owner = self.slabs.owner(c)
        # lost particles: owned by the rank their last position names
        mine = owner == self.rank
        near = alive & ~mine & self.slabs.near(c, self.rank)
        keep = mine | near
        out = {name: values[keep] for name, values in arrays.items()}
        out["halo"] = np.where(near, self.slabs.halo_flags(c, self.rank), 0)[keep].astype(np.uint8)
        order = np.argsort(out["id"], kind="stable")
        return {name: values[order] for name, values in out.items()}

    def _allocate(self, local: dict, attributes: dict) -> None:
        """A solver whose arrays hold ``local`` (1.1 x its count, at least 64 free slots: a
        free slot costs every kernel a skipped thread; outgrowing it re-allocates)."""
        from .solver import Solver

        count = len(local["id"])
        capacity = max(int(math.ceil(CAPACITY_MARGIN * count)), count + 64)
        if self.size == 1:
            capacity = count  # (one rank holds everything, always)
        old = self.solver
        if old is not None:
            self._drain(old)
        restart = dict(attributes)
        restart.update(self._padded(local, capacity))
        model = _LocalModel(self.model, capacity, self.features, self.halo_levels)
        self.solver = Solver(
            model,
            device=self.device_name,
            use_graph=self.use_graph,
            restart=restart,
            threads=self.threads_wanted,
        )
        self.capacity = capacity
        self.compile_seconds = self.solver.prepare_distributed()
        if old is not None:  # (the clock's target goes on: advance_to set it on the old arrays)
            target = float(old.clock.numpy()[TARGET])
            with wp.ScopedDevice(self.solver.device):
                s = self.solver
                wp.launch(s.kernels.set_target, 1, inputs=[s.clock, s.counters, target])

    def _padded(self, local: dict, capacity: int) -> dict:
        """``local`` followed by free slots up to ``capacity`` (body LOST, FREE_SLOT: never a
        neighbour, never counted, dropped at the next exchange)."""
        count = len(local["id"])
        out = {}
        for name, values in local.items():
            pad = np.zeros((capacity - count, *values.shape[1:]), dtype=values.dtype)
            if name == "body":
                pad[:] = LOST
            elif name == "halo":
                pad[:] = FREE_SLOT
            elif name in ("rho", "rho_back", "rho_prev"):
                pad[:] = self.model.constants["rest_density"]
            out[name] = np.concatenate([values, pad])
        return out

    # -- the step loop --------------------------------------------------------------------------
    def advance_to(self, target: float, should_stop=None, on_batch=None) -> bool:
        """Step every rank until the clock reaches ``target`` (or the run halts, or
        ``should_stop`` returns true on some rank); then gather the frame, the series and the
        failure on rank 0. Returns whether ``target`` was reached."""
        s = self.solver
        with wp.ScopedDevice(s.device):
            wp.launch(s.kernels.set_target, 1, inputs=[s.clock, s.counters, float(target)])
        last = time.perf_counter()
        stop = False
        while True:
            clock, counters = self.solver.clock.numpy(), self.solver.counters.numpy()
            if counters[HALTED] or clock[TIME] >= clock[TARGET] or stop:
                break
            poll = False
            now = time.perf_counter()
            if now - last >= PROGRESS_SECONDS:
                last = now
                poll = True
                if on_batch is not None:
                    on_batch(float(clock[TIME]), float(clock[DT_STABLE]))
            asked = bool(poll and should_stop is not None and should_stop())
            stop = self._one_step(asked)
        clock = self.solver.clock.numpy()
        self._gather()
        return bool(clock[TIME] >= clock[TARGET]) and not stop

    def _one_step(self, stop_asked: bool) -> bool:
        s = self.solver
        src, dst = s.current, 1 - s.current
        started = time.perf_counter()
        with wp.ScopedDevice(s.device):
            s.replay_passes(src)
            wp.synchronize_device(s.device)
            middle = time.perf_counter()
            stop = self._reduce_slots(stop_asked)
            reduced = time.perf_counter()
            s.replay_clock(src)
            s.current = dst
            counters = s.counters.numpy()
            s._drain_series(counters)
            done = time.perf_counter()
            self._exchange()
        ended = time.perf_counter()
        self.step_seconds += (middle - started) + (done - reduced)
        self.exchange_seconds += (reduced - middle) + (ended - done)
        self.local_steps += 1
        steps = self.local_steps
        if steps == TIMING_START:  # (the first steps load modules and warm caches: not timed)
            self._balanced_at = self.step_seconds
        if steps in FIRST_REBALANCES or steps % self.rebalance_interval == 0:
            self._maybe_rebalance()
        return stop

    def _slot_buffer(self, slots: int):
        """The device buffers of the slot transfers (kept while the solver is)."""
        key = (id(self.solver), slots)
        if getattr(self, "_slot_key", None) != key:
            with wp.ScopedDevice(self.solver.device):
                self._slot_packed = wp.empty(8 * slots, dtype=wp.float64)
                self._slot_values = wp.empty(16, dtype=wp.float64)
            self._slot_key = key
        return self._slot_packed

    def _slot_arrays(self):
        w = self.solver.scratch
        names = (
            "block_min_dt",
            "block_max_speed",
            "block_max_density_deviation",
            "block_nonfinite",
            "block_lost",
            "block_worst_index",
            "block_min_gap",
            "block_gap_index",
        )
        return w, names

    def _reduce_slots(self, stop_asked: bool) -> bool:
        """Reduce this step's slots over ranks and write the result into slot 0 (the others
        neutral), so that every rank's clock kernel sees the global step. Returns whether some
        rank asked to stop."""
        s = self.solver
        p = s.params
        w, names = self._slot_arrays()
        slots = min(p.block_count, p.fold_count)
        k = s.kernels
        packed = self._slot_buffer(slots)
        with wp.ScopedDevice(s.device):  # (one transfer: the slots packed by reduce.read_slots)
            wp.launch(k.read_slots, slots, inputs=[w, slots, packed])
            flat = packed.numpy()
        host = {
            name: flat[i * slots : (i + 1) * slots].astype(
                wp.dtype_to_numpy(getattr(w, name).dtype)
            )
            for i, name in enumerate(names)
        }
        bodies = int(p.force_body_count) if self.model.features.force_bodies else 0
        forces = torques = None
        if bodies:
            forces = w.block_force[: slots * bodies].numpy().reshape(slots, bodies, -1)
            torques = w.block_torque[: slots * bodies].numpy().reshape(slots, bodies, -1)
            real = forces.dtype
            forces = forces.astype(np.float64).sum(axis=0)
            torques = torques.astype(np.float64).sum(axis=0)
        deviation = host["block_max_density_deviation"]
        gap = host["block_min_gap"]
        worst_slot = int(np.argmax(deviation))
        gap_slot = int(np.argmin(gap))
        mine = np.array(
            [
                float(host["block_min_dt"].min()),
                float(host["block_max_speed"].max()),
                float(deviation[worst_slot]),
                float(host["block_nonfinite"].sum()),
                float(host["block_lost"].sum()),
                float(gap[gap_slot]),
                1.0 if stop_asked else 0.0,
            ]
        )
        row = mine if forces is None else np.concatenate([mine, forces.ravel(), torques.ravel()])
        table = np.empty((self.size, len(row)))
        self.comm.Allgather(row, table)
        worst_rank = int(np.argmax(table[:, 2]))
        gap_rank = int(np.argmin(table[:, 5]))
        first = worst_slot if worst_rank == self.rank else -1
        gap_first = gap_slot if gap_rank == self.rank else -1
        values = {
            "block_min_dt": table[:, 0].min(),
            "block_max_speed": table[:, 1].max(),
            "block_max_density_deviation": table[worst_rank, 2],
            "block_nonfinite": table[:, 3].sum(),
            "block_lost": table[:, 4].sum(),
            "block_min_gap": table[gap_rank, 5],
            "block_worst_index": host["block_worst_index"][first] if first >= 0 else -1,
            "block_gap_index": host["block_gap_index"][gap_first] if gap_first >= 0 else -1,
        }
        neutral = {
            "block_min_dt": 1.0e30,
            "block_max_speed": 0.0,
            "block_max_density_deviation": 0.0,
            "block_nonfinite": 0,
            "block_lost": 0,
            "block_min_gap": 1.0e30,
            "block_worst_index": -1,
            "block_gap_index": -1,
        }
        row = np.array([values[n] for n in names] + [neutral[n] for n in names], np.float64)
        upload = self._slot_values
        with wp.ScopedDevice(s.device):  # (one transfer: reduce.write_slots fills every slot)
            upload.assign(row)
            wp.launch(k.write_slots, slots, inputs=[w, upload])
        if bodies:
            width_f = forces.shape[1]
            width_t = torques.shape[1]
            base = len(mine)
            total_f = table[:, base : base + bodies * width_f].sum(axis=0)
            total_t = table[:, base + bodies * width_f :].sum(axis=0)
            f = np.zeros((slots, bodies, width_f))
            t = np.zeros((slots, bodies, width_t))
            f[0] = total_f.reshape(bodies, width_f)
            t[0] = total_t.reshape(bodies, width_t)
            _write(w.block_force, f.reshape(slots * bodies, width_f).astype(real), 0)
            _write(w.block_torque, t.reshape(slots * bodies, width_t).astype(real), 0)
        return bool(table[:, 6].max() > 0.0)

    # -- exchange -------------------------------------------------------------------------------
    def _state_arrays(self) -> dict:
        s = self.solver.states[self.solver.current]
        return {name: getattr(s, name) for name in self.solver.kernels.State.vars}

    def _exchange(self) -> None:
        if self.device_exchange:
            self._exchange_on_device()
        else:
            self._exchange_on_host()

    def _plan(self, c: np.ndarray, halo: np.ndarray, body: np.ndarray) -> tuple:
        """Who goes where: the rows for each rank, and (after the ``alltoall`` of the rows) the
        slots that are free; ``c`` is the axis coordinate of every slot."""
        owned = halo == 0
        movers = np.flatnonzero(owned & (body != LOST))
        mc = c[movers]
        picks = [
            None if q == self.rank else movers[self.slabs.near(mc, q)] for q in range(self.size)
        ]
        leaving = movers[self.slabs.owner(mc) != self.rank]
        near = self.slabs.near(c[leaving], self.rank)
        # free: the old copies (and free slots), and what left and is no longer near; what
        # left but is still near stays as a copy (its new owner sends it from now on)
        free = np.concatenate([np.flatnonzero(~owned), leaving[~near]])
        kept = leaving[near]
        return picks, free, kept, self.slabs.halo_flags(c[kept], self.rank)

    def _incoming(self, received: list, empty: dict) -> dict:
        incoming = {
            name: np.concatenate([p[name] for p in received]) if received else empty[name][:0]
            for name in empty
        }
        rc = incoming["x"][:, self.slabs.axis].astype(np.float64)
        copy = self.slabs.owner(rc) != self.rank
        incoming["halo"] = np.where(copy, self.slabs.halo_flags(rc, self.rank), 0).astype(np.uint8)
        count = len(incoming["id"])
        self.exchanged_particles += count
        self.migrated += int(np.count_nonzero(incoming["halo"] == 0))
        return incoming

    def _exchange_on_device(self) -> None:
        """``_exchange_on_host``'s moves with the plan made and the rows moved on the device
        (``kernels.exchange``): a kernel classifies every slot (sent to which ranks, free, kept
        as a copy), a scan compacts the slots that take part, and only those slots' flags and
        the rows sent and received cross the host link; the host's work is the halo's size,
        not the rank's. Bit for bit the host path's decisions (the same float64 compares)."""
        from .kernels import exchange as X

        arrays = self._state_arrays()
        s = self.solver
        n = s.particle_count
        others = [q for q in range(self.size) if q != self.rank]
        if len(others) > 32:  # (the send mask's bits: past 32 ranks, the host plan)
            return self._exchange_on_host()
        slabs = self.slabs
        cuts = slabs.cuts
        bounds = [float(cuts[q + k]) for q in others for k in (0, 1)]
        bounds += [float(cuts[self.rank]), float(cuts[self.rank + 1])]
        own_lo = -np.inf if self.rank == 0 else float(cuts[self.rank])
        own_hi = np.inf if self.rank == self.size - 1 else float(cuts[self.rank + 1])
        w = self._exchange_scratch(n)
        with wp.ScopedDevice(s.device):
            wp.launch(X.axis_coordinate, n, inputs=[arrays["x"], slabs.axis, w["coordinate"]])
            w["bounds"].assign(np.asarray(bounds, dtype=np.float64))
            wp.launch(
                X.classify_slots,
                n,
                inputs=[
                    w["coordinate"],
                    arrays["halo"],
                    arrays["body"],
                    w["bounds"],
                    len(others),
                    own_lo,
                    own_hi,
                    slabs.halo,
                    slabs.period,
                    LOST,
                    w["interesting"],
                    w["sends"],
                    w["fate"],
                ],
            )
            wp.utils.array_scan(w["interesting"], w["position"], inclusive=False)
            inputs = [w["interesting"], w["position"], w["compact"], w["total"]]
            wp.launch(X.compact_slots, n, inputs=inputs)
            m = int(w["total"].numpy()[0])
            plan = np.zeros((0, 4))
            if m:  # (one transfer: slot, send mask, fate and coordinate of each, as float64)
                packed = w["plan"][: 4 * m]
                inputs = [w["compact"], w["sends"], w["fate"], w["coordinate"], packed]
                wp.launch(X.pack_plan, m, inputs=inputs)
                plan = packed.numpy().reshape(m, 4)
        self.link_bytes += 4 + 32 * m
        slots = plan[:, 0].astype(np.int64)
        mask = plan[:, 1].astype(np.uint32)
        fate = plan[:, 2].astype(np.uint8)
        taking = {"coordinate": plan[:, 3]}
        picks = [None] * self.size
        for t, q in enumerate(others):
            picks[q] = slots[((mask >> np.uint32(t)) & np.uint32(1)) != 0].astype(np.int64)
        free = slots[fate == 1].astype(np.int64)
        stay_as_copies = slots[fate == 2].astype(np.int64)
        stay_flags = slabs.halo_flags(taking["coordinate"][fate == 2], self.rank)
        self._move_rows_on_device(arrays, picks, free, stay_as_copies, stay_flags)

    def _empty_rows(self, arrays: dict) -> dict:
        """Zero-row NumPy arrays of each State field's dtype and shape (made once)."""
        if getattr(self, "_empty", None) is None:
            self._empty = {name: array[:0].numpy() for name, array in arrays.items()}
        return self._empty

    def _exchange_scratch(self, n: int) -> dict:
        """The device exchange's work arrays for n slots (kept while the capacity is)."""
        w = getattr(self, "_exchange_work", None)
        if w is not None and w["n"] == n and w["device"] == self.solver.device:
            return w
        with wp.ScopedDevice(self.solver.device):
            w = {
                "n": n,
                "device": self.solver.device,
                "coordinate": wp.empty(n, dtype=wp.float64),
                "interesting": wp.empty(n, dtype=wp.int32),
                "position": wp.empty(n, dtype=wp.int32),
                "compact": wp.empty(n, dtype=wp.int32),
                "sends": wp.empty(n, dtype=wp.uint32),
                "fate": wp.empty(n, dtype=wp.uint8),
                "total": wp.zeros(1, dtype=wp.int32),
                "bounds": wp.empty(2 * self.size, dtype=wp.float64),
                "plan": wp.empty(4 * n, dtype=wp.float64),  # (pack_plan's rows)
                "sent": wp.empty(n, dtype=wp.int32),  # the slots sent
                "filled": wp.empty(n, dtype=wp.int32),  # the slots written (received, freed, kept)
            }
        self._exchange_work = w
        return w

    def _move_rows_on_device(self, arrays, picks, free, stay_as_copies, stay_flags) -> None:
        """Gather the rows sent, ``alltoall`` them, scatter the rows received into free slots
        (``kernels.exchange``); the leftover free slots become FREE_SLOT, the leavers kept as
        copies take their halo flags."""
        from .kernels.exchange import gather_rows, scatter_rows

        device = self.solver.device
        w = self._exchange_scratch(self.solver.particle_count)
        sent = np.concatenate([p for p in picks if p is not None] or [np.zeros(0, np.int64)])
        rows = {}
        if not len(sent):  # (nothing to send: empty rows of each field's shape, no transfer)
            rows = {name: empty.copy() for name, empty in self._empty_rows(arrays).items()}
        else:
            with wp.ScopedDevice(device):
                index = w["sent"][: len(sent)]
                index.assign(sent.astype(np.int32))
                for name, array in arrays.items():
                    out = wp.empty(len(sent), dtype=array.dtype)
                    wp.launch(gather_rows, len(sent), inputs=[array, index, out])
                    rows[name] = out.numpy()
                    self.link_bytes += rows[name].nbytes
        packs, start = [], 0
        for p in picks:
            if p is None:
                packs.append(None)
                continue
            packs.append({n: v[start : start + len(p)] for n, v in rows.items()})
            start += len(p)
        received = [p for q, p in enumerate(self.comm.alltoall(packs)) if q != self.rank]
        incoming = self._incoming(received, rows)
        count = len(incoming["id"])
        if count > len(free):  # outgrown: new arrays from the whole state (rare)
            host = {name: array.numpy() for name, array in arrays.items()}
            host["halo"][stay_as_copies] = stay_flags
            self._reallocate(host, free, incoming)
            return
        rest = free[count:]
        # one index upload: the slots that take the received rows (every field), then the rest
        # of the free slots (body LOST, FREE_SLOT), then the leavers kept as copies (halo flags)
        filled = np.concatenate([free, stay_as_copies]).astype(np.int32)
        lost = np.full(len(rest), LOST, dtype=incoming["body"].dtype)
        moves = {
            "body": (len(free), np.concatenate([incoming["body"], lost])),
            "halo": (
                len(filled),
                np.concatenate(
                    [incoming["halo"], np.full(len(rest), FREE_SLOT, np.uint8), stay_flags]
                ),
            ),
        }
        if len(filled) == 0:
            return
        with wp.ScopedDevice(device):
            where = w["filled"][: len(filled)]
            where.assign(filled)
            self.link_bytes += filled.nbytes
            for name, array in arrays.items():
                k, values = moves.get(name, (count, incoming[name]))
                if k == 0:
                    continue
                upload = wp.array(np.ascontiguousarray(values), dtype=array.dtype)
                wp.launch(scatter_rows, k, inputs=[upload, where[:k], array])
                self.link_bytes += values.nbytes

    def _reallocate(self, host: dict, free: np.ndarray, incoming: dict) -> None:
        """New arrays, 1.1 x what is held: the kept slots and the received rows."""
        self.reallocations += 1
        kept = np.ones(len(host["halo"]), dtype=bool)
        kept[free] = False
        local = {n: np.concatenate([v[kept], incoming[n]]) for n, v in host.items()}
        self._allocate(local, self._clock_attributes())

    def _exchange_on_host(self) -> None:
        """Migrants to their owners, fresh halo copies from every rank (module doc), in place:
        the received particles fill the slots of the old copies and of the particles that left
        (the next sort orders every cell by id whatever the slots), the rest become free. On
        the CPU the arrays' numpy views are the arrays: nothing is copied but the rows moved."""
        arrays = self._state_arrays()
        host = {name: array.numpy() for name, array in arrays.items()}
        halo = host["halo"]
        c = host["x"][:, self.slabs.axis].astype(np.float64)
        picks, free, stay_as_copies, stay_flags = self._plan(c, halo, host["body"])
        packs = [None if p is None else {n: v[p] for n, v in host.items()} for p in picks]
        received = [p for q, p in enumerate(self.comm.alltoall(packs)) if q != self.rank]
        halo[stay_as_copies] = stay_flags
        incoming = self._incoming(received, host)
        count = len(incoming["id"])
        if count > len(free):
            self._reallocate(host, free, incoming)
            return
        slots, rest = free[:count], free[count:]
        for name, values in host.items():
            values[slots] = incoming[name]
        host["body"][rest] = LOST
        halo[rest] = FREE_SLOT
        if not self.solver.device.startswith("cpu"):  # (host copies of a GPU's arrays go back)
            for name, array in arrays.items():
                array.assign(host[name])
                self.link_bytes += 2 * host[name].nbytes

    def _clock_attributes(self) -> dict:
        s = self.solver
        attributes = {
            "time": s.time,
            "step": s.steps,
            "dt_stable": s.stable_dt,
            "next_sample": s.next_sample,
            "dt_prev": s.dt_prev,
        }
        rigid = s.rigid_state()
        if rigid is not None:
            attributes["rigid_state"] = rigid
        return attributes

    def _maybe_rebalance(self) -> None:
        """New cuts where the measured load is off: each rank's compute time since the last
        check (its step graphs, waits left out) spread over the particles it owns gives their
        cost; when the slowest rank's time exceeds the mean by more than the tolerance, the
        cuts move to the quantiles of that cost (a histogram along the axis, reduced over
        ranks), and an exchange hands the particles to their new owners. Where every particle
        costs the same this is the particle count's balance; walls with no fluid near (cheap)
        and crowded fluid (dear) weigh what they cost. The run's result does not depend on
        where the cuts are (exact halo, (cell, id) order), only its speed does."""
        elapsed = self.step_seconds - self._balanced_at
        self._balanced_at = self.step_seconds
        host = {name: array.numpy() for name, array in self._state_arrays().items()}
        held = (host["halo"] == 0) & (host["body"] != LOST)
        c = host["x"][held, self.slabs.axis].astype(np.float64)
        times = np.array(self.comm.allgather(elapsed), dtype=np.float64)
        if times.mean() <= 0.0 or times.max() <= (1.0 + self.rebalance_tolerance) * times.mean():
            return
        cost = elapsed / max(len(c), 1)  # [s] per particle of this rank
        lo = self.comm.allreduce(float(c.min()) if len(c) else np.inf, op=_op("MIN"))
        hi = self.comm.allreduce(float(c.max()) if len(c) else -np.inf, op=_op("MAX"))
        edges = np.linspace(lo, hi, HISTOGRAM_BINS + 1)
        histogram = np.histogram(c, bins=edges)[0].astype(np.float64) * cost
        total = np.empty_like(histogram)
        self.comm.Allreduce(histogram, total, op=_op("SUM"))
        cumulative = np.cumsum(total) / total.sum()
        inner = [
            edges[1 + min(int(np.searchsorted(cumulative, k / self.size)), HISTOGRAM_BINS - 1)]
            for k in range(1, self.size)
        ]
        cuts = self.slabs.cuts.copy()
        # half way to the balanced cuts: the measured times are noisy (shared cores), so a
        # damped move converges where a full one can overshoot and oscillate
        target = np.maximum.accumulate(np.asarray(inner))
        cuts[1:-1] = cuts[1:-1] + REBALANCE_DAMPING * (target - cuts[1:-1])
        self.slabs = dataclasses.replace(self.slabs, cuts=cuts)
        self.rebalances += 1
        self._exchange()

    # -- gathering (collective, once per advance_to) ----------------------------------------------
    def _drain(self, solver) -> None:
        counters = solver.counters.numpy()
        solver._drain_series(counters)
        for (group, name), rows in solver.take_series().items():
            self._pending_series.setdefault((group, name), []).append(rows)

    def _gather(self) -> None:
        """The owned particles of every rank on rank 0 (by id), the series (each probe from the
        rank that owns its point), the failure."""
        started = time.perf_counter()
        self._drain(self.solver)
        local = self.solver.fields()
        owned = local["halo"] == 0
        mine = {name: values[owned] for name, values in local.items() if name != "halo"}
        parts = self.comm.gather(mine, root=0)
        failure = self.solver.failure()
        if failure is not None:
            failure.pop("state", None)
        failures = self.comm.gather(failure, root=0)
        series = self.comm.gather(self._pending_series, root=0)
        self._pending_series = {}
        self.gathers += 1
        if self.rank != 0:
            self._fields, self._series_out = None, {}
            self._failure = self.comm.bcast(None, root=0)  # (the same halt on every rank)
            self.gather_seconds += time.perf_counter() - started
            return
        joined = {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}
        order = np.argsort(joined["id"], kind="stable")
        self._fields = {name: values[order] for name, values in joined.items()}
        chosen = None
        for candidate in failures:
            if candidate is not None and (chosen is None or candidate["particle_id"] >= 0):
                chosen = candidate
        self.comm.bcast(chosen, root=0)
        if chosen is not None:
            chosen["state"] = self._fields
        self._failure = chosen
        self.gather_seconds += time.perf_counter() - started
        self._series_out = self._combine_series(series)

    def _combine_series(self, series: list) -> dict:
        out = {}
        keys = series[0].keys()
        for key in keys:
            group, name = key
            per_rank = [np.concatenate(s[key]) if key in s and s[key] else None for s in series]
            if group != "probes":
                out[key] = per_rank[0]  # the same rows on every rank (global slot sums)
                continue
            rows = per_rank[0].copy()
            owners = self._probe_owners(name, per_rank)
            for r, rank_rows in enumerate(per_rank):
                pick = owners == r
                if rank_rows is not None and pick.any():
                    rows[pick] = rank_rows[pick]
            out[key] = rows
        return out

    def _probe_owners(self, name: str, per_rank: list) -> np.ndarray:
        """Per sample row, the rank whose slab holds the probe's point (a wave gauge across a
        cut of its own axis: the rank whose slab holds the surface it reports)."""
        probe = next(p for p in self.model.scene.probes if p.name == name)
        axis = self.slabs.axis
        rows = len(per_rank[0])
        bottom, top = probe.ends()  # (a point probe: the same point twice)
        if bottom[axis] == top[axis]:  # the cut axis does not run along the sampled line
            return np.full(rows, int(self.slabs.owner(np.array([float(bottom[axis])]))[0]))
        owners = np.zeros(rows, dtype=np.int64)  # a gauge's vertical line cut by the slabs
        for r, rank_rows in enumerate(per_rank):
            values = rank_rows[:, 1]
            inside = np.isfinite(values) & (self.slabs.owner(values) == r)
            owners[inside] = r
        return owners

    # -- what runner reads (every rank calls; rank 0's are the run's) -----------------------------
    def fields(self) -> dict:
        return self._fields

    def take_series(self) -> dict:
        out, self._series_out = getattr(self, "_series_out", {}), {}
        return out

    def failure(self) -> dict | None:
        return self._failure

    def statistics(self) -> dict:
        return self.solver.statistics()

    def series_columns(self) -> dict:
        return self.solver.series_columns()

    def rigid_state(self):
        return self.solver.rigid_state()

    def open_counts(self):
        return None

    def floating_bodies(self) -> list:
        return self.solver.floating_bodies()

    @property
    def device(self) -> str:
        return self.solver.device

    @property
    def threads(self) -> int:
        return self.solver.threads

    @property
    def time(self) -> float:
        return self.solver.time

    @property
    def steps(self) -> int:
        return self.solver.steps

    @property
    def stable_dt(self) -> float:
        return self.solver.stable_dt

    @property
    def next_sample(self) -> float:
        return self.solver.next_sample

    @property
    def dt_prev(self) -> float:
        return self.solver.dt_prev

    @property
    def halted(self) -> bool:
        return self.solver.halted

    def step(self, count: int, mark=None) -> None:
        """``count`` steps towards the scene's end time (the benchmark's entry; ``mark`` is not
        timed per phase here)."""
        s = self.solver
        with wp.ScopedDevice(s.device):
            end = float(self.model.end_time)
            wp.launch(s.kernels.set_target, 1, inputs=[s.clock, s.counters, end])
        for _ in range(count):
            self._one_step(False)

    def reset_statistics(self) -> None:
        """Start ``communication()``'s sums afresh (a benchmark after its warm-up steps); the
        balance checks keep their schedule."""
        self.step_seconds = self.exchange_seconds = self._balanced_at = 0.0
        self.exchanged_particles = self.link_bytes = 0
        self._steps_at_reset = self.local_steps

    def communication(self) -> dict:
        """Wall time in the step's graphs and in the exchange and reductions (host, MPI), the
        steps, the copies received per step, re-balances and re-allocations of this rank
        (since the start or the last ``reset_statistics``)."""
        counted = self.local_steps - self._steps_at_reset
        steps = max(counted, 1)
        return {
            "rank": self.rank,
            "ranks": self.size,
            "steps": counted,
            "step_seconds": self.step_seconds,
            "exchange_seconds": self.exchange_seconds,
            "exchange_share": self.exchange_seconds
            / max(self.exchange_seconds + self.step_seconds, 1e-30),
            "received_per_step": self.exchanged_particles / steps,
            "gathers": self.gathers,
            "gather_seconds": self.gather_seconds,
            "device_exchange": self.device_exchange,
            "link_bytes_per_step": self.link_bytes / steps,  # device <-> host, exchanges only
            "state_bytes_per_particle": sum(
                wp.types.type_size_in_bytes(a.dtype) for a in self._state_arrays().values()
            ),
            "migrated": self.migrated,
            "capacity": self.capacity,
            "halo_width_m": self.slabs.halo,
            "axis": self.slabs.axis,
            "cuts": self.slabs.cuts.tolist(),
            "rebalances": self.rebalances,
            "reallocations": self.reallocations,
        }


def _write(array, data: np.ndarray, offset: int) -> None:
    """array[offset:offset + len(data)] = data (in place on the CPU, a copy to a GPU)."""
    if array.device.is_cpu:
        view = array.numpy()
        view[offset : offset + len(data)] = data
    else:  # (only the rows written cross the link)
        rows = wp.array(np.ascontiguousarray(data), dtype=array.dtype, device=array.device)
        wp.copy(array, rows, dest_offset=offset, count=len(data))


def _op(name: str):
    from mpi4py import MPI

    return getattr(MPI, name)
