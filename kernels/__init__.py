"""Warp kernels of warpsph (installed as ``warpsph.kernels``).

Warp code only: ``@wp.func`` helpers and ``@wp.kernel`` factories grouped by physics. No I/O and
no NumPy. Every factory takes a frozen, hashable feature set (duck-typed: ``dim``, ``precision``,
``kernel``, ``density``, ... see ``warpsph.model.Features``) and closes over it, so a scene
compiles only what it uses (``wp.static`` branches, dimension and precision as closure types).
"""

from .step import StepKernels, step_kernels

__all__ = ["StepKernels", "step_kernels"]
