"""All kernels of one feature set, built once per feature set (cached)."""

import functools
from dataclasses import dataclass, fields

from .clock import make_clock_kernels
from .common import toolkit
from .contact import make_contact_kernel
from .density import make_density_kernels
from .fused import make_fused_kernel
from .grid import make_grid_kernels
from .integrate import make_integration_kernels
from .momentum import make_interaction_kernel
from .open_boundary import make_open_boundary_kernels
from .probes import make_probe_kernels
from .reduce import reduction_functions
from .rigid import make_rigid_functions
from .walls import make_wall_kernel


@dataclass(frozen=True)
class StepKernels:
    """The kernels of one time step, specialised for a feature set; ``None`` where not needed."""

    Params: type
    State: type
    Scratch: type
    Tables: type
    advance_bodies: object | None
    advance: object | None
    cell_keys: object
    reorder: object
    cell_ranges: object
    count_keys: object
    density_pass: object | None
    accept_density: object | None
    density_gradient: object | None
    wall_state: object | None
    interaction: object | None
    contact: object | None
    fused_pass: object | None
    finish: object
    fold: object
    advance_clock: object
    set_target: object
    sample_probes: object | None
    sample_clock: object | None
    # open boundaries (open_boundary.py): None without them
    open_transfer: object | None = None
    open_free_slots: object | None = None
    open_spawn: object | None = None
    open_state: object | None = None
    # one rank of an MPI run (warpsph.distributed): the cell keys from the (cell, id) sort, and
    # the reduction slots read and written in one transfer each (reduce.py)
    narrow_keys: object | None = None
    read_slots: object | None = None
    write_slots: object | None = None

    def modules(self):
        """The Warp modules these kernels compile into (one per kernel)."""
        kernels = [getattr(self, f.name) for f in fields(self) if f.name not in TYPES]
        return [k.module for k in kernels if k is not None]


TYPES = ("Params", "State", "Scratch", "Tables")
"""The struct types of a step (``StepKernels`` fields that are not kernels)."""


@functools.cache
def step_kernels(features) -> StepKernels:
    """Every kernel of a step for ``features``, each under its own name; the wall pass, the
    probe kernels, the density-gradient pass and the floating bodies' kernel only where the
    scene has walls, probes, the Antuono diffusion and floating bodies; with the Verlet scheme
    the fused pass instead of the density and interaction passes, and no ``advance``."""
    passes = (
        [make_fused_kernel(features)] if features.verlet else [make_interaction_kernel(features)]
    )
    slots = reduction_functions(features)
    kernels = [
        *make_grid_kernels(features),
        *make_density_kernels(features),
        *passes,
        *make_integration_kernels(features),
        slots.fold,
        *([slots.read_slots, slots.write_slots] if features.distributed else []),
        *make_clock_kernels(features),
    ]
    if features.walls:
        kernels.append(make_wall_kernel(features))
    if features.probes:
        kernels.extend(make_probe_kernels(features))
    if features.floating_bodies:
        kernels.append(make_rigid_functions(features)[2])
    if features.floating_contact:
        kernels.append(make_contact_kernel(features))
    tk = toolkit(features)
    opened = {}
    if features.open_boundaries:
        transfer, free_slots, spawn, state = make_open_boundary_kernels(features)
        opened = dict(
            open_transfer=transfer, open_free_slots=free_slots, open_spawn=spawn, open_state=state
        )
    named = {
        "advance_bodies": None,
        "advance": None,
        "density_pass": None,
        "accept_density": None,
        "interaction": None,
        "contact": None,
        "fused_pass": None,
        "wall_state": None,
        "sample_probes": None,
        "sample_clock": None,
        "density_gradient": None,
        "narrow_keys": None,
        "read_slots": None,
        "write_slots": None,
    }
    named.update({kernel.func.__name__: kernel for kernel in kernels})
    return StepKernels(**{name: getattr(tk, name) for name in TYPES}, **named, **opened)
