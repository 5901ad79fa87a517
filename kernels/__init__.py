"""Warp kernels of warpsph (installed as ``warpsph.kernels``).

Warp code only: ``@wp.func`` helpers and ``@wp.kernel`` factories grouped by physics. No I/O and
no NumPy. Every factory takes a frozen, hashable feature set (duck-typed: ``dim``, ``precision``,
``kernel``, ``density``, ... see ``warpsph.model.Features``) and closes over it, so a scene
compiles only what it uses (``wp.static`` branches, dimension and precision as closure types).

Modules: ``types`` (every device quantity declared once: constants, state, scratch, model
tables), ``smoothing`` (W and its gradient), ``eos`` (device and host EOS), ``common`` (grid
cells, pair vectors and ``neighbour_sum``, the one walk over neighbours every pair pass uses),
``grid`` (keys, reorder, cell table), ``density``, ``walls``, ``momentum``, ``probes`` (the pair
passes: each states its pair term), ``integrate`` (kick-drift-kick), ``reduce`` (reduction
slots), ``clock`` (clock, health monitor, force series), ``step`` (all kernels of a step),
``exchange`` (the MPI exchange's row moves on the device).
"""

from .step import StepKernels, step_kernels

__all__ = ["StepKernels", "step_kernels"]
