"""Free-surface reconstruction of run files: one mesh per frame and a ParaView collection.

3D (``splashsurf``, Löschner et al.; the ``surface`` extra, ``pip install warpsph[surface]``):
the fluid particles' colour field ("density") is summed with splashsurf's cubic kernel on a
marching-cubes grid, and the mesh is its iso-surface

    c(x) = sum_j (V / rho0) rho0 W(|x - x_j|, l) = iso,    V = 4/3 pi r^3,

with splashsurf's recommended settings relative to its particle radius r ("Recommended
settings" in the splashsurf README): r = 1.5 x the simulation's particle radius dx/2 =
0.75 dx, smoothing length l = 1.2 r (kernel support 2 l = 1.8 dx), marching-cubes cell
0.5 r = 0.375 dx, iso = 0.6. On a block of particles at rest these put the mesh within a few
hundredths of dx of the block's faces (the particles' extent + dx/2). Pressure p [Pa],
velocity v [m/s] and density rho [kg/m^3] are interpolated onto the vertices (splashsurf's SPH
interpolation), named as in the run file and ``warpsph export --vtk``.

2D (splashsurf is 3D only): the free-surface line is the 1/2 contour of the Shepard colour
field, the kernel's zeroth moment with the run's own kernel and smoothing length h,

    c(x) = sum_j V_j W(|x - x_j|, h),    V_j = m_j / rho_j = rho0 dx^2 / rho_j,

which is 1 inside the fluid and 1/2 where a half-plane of fluid ends (the particles' extent +
dx/2 for a lattice at rest). It is sampled on a grid of ``cube_size`` (default dx/2) and
contoured (contourpy, matplotlib's contouring engine) into closed polylines around the fluid
(the wetted walls included: only fluid particles count); p, v and rho are Shepard-interpolated
onto the line's points, sum_j V_j f_j W / c.

Only fluid particles count (walls, structures and particles that left the domain are left
out). Each frame's mesh is written atomically (VTK XML PolyData .vtp, or .ply in 3D) and a
.pvd collection lists them with the simulated times, as ``post.export_vtk`` does for the
particles (for .ply, which ParaView's .pvd reader cannot read, a CSV of time and file).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .kernels.smoothing import kernel_normalisation, kernel_shape_host
from .kernels.types import FLUID
from .runfile import RunFile

__all__ = ["SURFACE_DEFAULTS", "surface", "surface_parameters", "surface_line_2d"]

SURFACE_DEFAULTS = {
    "particle_radius": 0.75,  # x dx: 1.5 x the simulation's particle radius dx/2 (splashsurf)
    "smoothing_length": 1.2,  # x the particle radius (splashsurf); 2D: the run's h
    "cube_size": 0.5,  # x the particle radius (splashsurf); 2D: x dx
    "iso": {3: 0.6, 2: 0.5},  # splashsurf's threshold; 2D: half the interior colour
}
"""Default reconstruction parameters, relative as commented (``surface_parameters`` makes
them SI for a run)."""

FORMATS = ("vtp", "ply")

EMPTY_PLY = (
    "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
    "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n"
)
"""The PLY file of a frame without fluid (no surface)."""


def surface_parameters(
    dim: int,
    dx: float,
    h: float,
    particle_radius=None,
    smoothing_length=None,
    cube_size=None,
    iso=None,
) -> dict:
    """The reconstruction parameters in SI of a run of spacing ``dx`` [m] and smoothing length
    ``h`` [m]: every one given (not None) is checked, the others take ``SURFACE_DEFAULTS``.
    3D: particle_radius [m], smoothing_length [m] (splashsurf's: kernel support 2x),
    cube_size [m] (marching-cubes cell), iso (colour threshold). 2D: smoothing_length [m] (the
    kernel's h, support 2h), cube_size [m] (grid spacing), iso; no particle_radius."""
    for flag, value in (
        ("--particle-radius", particle_radius),
        ("--smoothing-length", smoothing_length),
        ("--cube-size", cube_size),
        ("--iso", iso),
    ):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise ValueError(f"{flag}={value}: allowed a number > 0")
    if iso is not None and dim == 2 and not iso < 1.0:
        raise ValueError(f"--iso={iso}: allowed a number in (0, 1) in 2D (1: the fluid's inside)")
    if dim == 2:
        if particle_radius is not None:
            raise ValueError(
                f"--particle-radius={particle_radius}: allowed in 3D only (the 2D line is the "
                f"contour of the run's own kernel sum; set --smoothing-length, --cube-size)"
            )
        params = {
            "smoothing_length": h if smoothing_length is None else float(smoothing_length),
            "cube_size": SURFACE_DEFAULTS["cube_size"] * dx if cube_size is None else cube_size,
            "iso": SURFACE_DEFAULTS["iso"][2] if iso is None else float(iso),
        }
    else:
        radius = SURFACE_DEFAULTS["particle_radius"] * dx
        radius = radius if particle_radius is None else float(particle_radius)
        params = {
            "particle_radius": radius,
            "smoothing_length": SURFACE_DEFAULTS["smoothing_length"] * radius
            if smoothing_length is None
            else float(smoothing_length),
            "cube_size": SURFACE_DEFAULTS["cube_size"] * radius
            if cube_size is None
            else float(cube_size),
            "iso": SURFACE_DEFAULTS["iso"][3] if iso is None else float(iso),
        }
    support = 2.0 * params["smoothing_length"]
    if params["cube_size"] > support:
        raise ValueError(
            f"--cube-size={params['cube_size']:g}: allowed at most the kernel support "
            f"2 x smoothing length = {support:g} m (a coarser grid misses the surface)"
        )
    return {key: float(value) for key, value in params.items()}


def surface(
    path,
    times=None,
    out_dir=None,
    fmt: str = "vtp",
    particle_radius=None,
    smoothing_length=None,
    cube_size=None,
    iso=None,
    smoothing_iters: int = 0,
    normals: bool = False,
    attributes: bool = True,
) -> list:
    """Free-surface meshes of the frames nearest ``times`` [s] (default: every frame) of run
    file ``path``: one file per frame, ``OUT/RUN_surface_NNNNNN.vtp`` (or ``.ply``, 3D only),
    and ``OUT/RUN_surface.pvd`` with the simulated times (``.ply``: ``RUN_surface_times.csv``),
    ``out_dir`` default ``RUN_surface/`` beside the run file. Returns the written paths, the
    collection last.

    Parameters in SI, defaults relative to the run's dx and h (``surface_parameters``; module
    docstring): ``particle_radius`` [m], ``smoothing_length`` [m], ``cube_size`` [m], ``iso``.
    3D only: ``smoothing_iters`` > 0 runs splashsurf's feature-weighted Laplacian smoothing
    (Löschner et al. 2023) that many times, after its marching-cubes mesh clean-up;
    ``normals`` adds vertex normals (area-weighted). ``attributes``: interpolate p [Pa],
    v [m/s] and rho [kg/m^3] onto the vertices (vtp only)."""
    path = Path(path)
    if fmt not in FORMATS:
        raise ValueError(f"--format={fmt}: allowed {' or '.join(FORMATS)}")
    if not (isinstance(smoothing_iters, (int, np.integer)) and smoothing_iters >= 0):
        raise ValueError(f"--smoothing-iters={smoothing_iters}: allowed an integer >= 0")
    run = RunFile(path)
    scene = run.scene
    dim = int(run.attrs["dim"])
    if dim == 2:
        if fmt == "ply":
            raise ValueError(
                "--format=ply: allowed vtp for a 2D run (its surface is a line; PLY holds "
                "faces, not polylines)"
            )
        if smoothing_iters:
            raise ValueError(
                f"--smoothing-iters={smoothing_iters}: allowed in 3D only (splashsurf meshes)"
            )
        if normals:
            raise ValueError("--normals: allowed in 3D only (splashsurf meshes)")
    else:
        try:
            import pysplashsurf  # noqa: F401
        except ImportError:
            raise ValueError(
                "warpsph surface of a 3D run: allowed where pysplashsurf is installed "
                "(pip install 'warpsph[surface]')"
            ) from None
    attributes = attributes and fmt == "vtp"  # (PLY keeps geometry and normals only)
    params = surface_parameters(
        dim, scene.dx, scene.smoothing_length, particle_radius, smoothing_length, cube_size, iso
    )
    if times:
        from .post import _pick_frames

        chosen, seen = [], set()
        for frame in _pick_frames(run, times):
            if frame.name not in seen:
                seen.add(frame.name)
                chosen.append(frame)
    else:
        chosen = run.frames()
    out_dir = Path(out_dir) if out_dir is not None else path.with_name(f"{path.stem}_surface")
    out_dir.mkdir(parents=True, exist_ok=True)
    rest_density = scene.fluid.rest_density
    written, entries = [], []
    for frame in chosen:
        data = frame.fields("x", "v", "rho", "p", "body")
        fluid = data["body"] == FLUID
        fields = {key: data[key][fluid] for key in ("x", "v", "rho", "p")}
        if dim == 2:
            mesh = surface_line_2d(
                fields,
                scene.dx,
                rest_density,
                scene.kernel,
                params["smoothing_length"],
                params["cube_size"],
                params["iso"],
                attributes=attributes,
            )
        else:
            mesh = _surface_mesh_3d(
                fields, rest_density, params, smoothing_iters, normals, attributes
            )
        mesh.field_data["TimeValue"] = np.array([frame.time])
        file = out_dir / f"{path.stem}_surface_{frame.name}.{fmt}"
        _save_atomic(mesh, file)
        written.append(file)
        entries.append((frame.time, file.name))
    if fmt == "vtp":
        from .post import write_pvd

        collection = write_pvd(out_dir / f"{path.stem}_surface.pvd", entries)
    else:
        from .tables import write_text_atomic

        lines = ["time_s,file"] + [f"{t!r},{name}" for t, name in entries]
        collection = write_text_atomic(
            out_dir / f"{path.stem}_surface_times.csv", "\n".join(lines) + "\n"
        )
    return [*written, collection]


def _surface_mesh_3d(fields, rest_density, params, smoothing_iters, normals, attributes):
    """A pyvista PolyData of splashsurf's reconstruction of the fluid particles ``fields``."""
    import pysplashsurf
    import pyvista as pv

    x = np.ascontiguousarray(fields["x"])
    real = np.float64 if x.dtype == np.float64 else np.float32  # float32: splashsurf's SIMD
    x = x.astype(real)
    if len(x) == 0:
        return pv.PolyData()
    extra = {}
    if attributes:
        extra["attributes_to_interpolate"] = {
            "p": np.ascontiguousarray(fields["p"], dtype=real),
            "v": np.ascontiguousarray(fields["v"], dtype=real),
            "rho": np.ascontiguousarray(fields["rho"], dtype=real),
        }
    radius = params["particle_radius"]
    result, _ = pysplashsurf.reconstruction_pipeline(
        x,
        particle_radius=radius,
        rest_density=rest_density,
        smoothing_length=params["smoothing_length"] / radius,  # (here in particle radii)
        cube_size=params["cube_size"] / radius,
        iso_surface_threshold=params["iso"],
        mesh_cleanup=smoothing_iters > 0,
        mesh_smoothing_iters=smoothing_iters if smoothing_iters > 0 else None,
        mesh_smoothing_weights=smoothing_iters > 0,
        compute_normals=bool(normals),
        **extra,
    )
    vertices = np.asarray(result.mesh.vertices, dtype=np.float64)
    triangles = np.asarray(result.mesh.triangles, dtype=np.int64).reshape(-1, 3)
    faces = np.column_stack([np.full(len(triangles), 3), triangles]).ravel()
    mesh = pv.PolyData(vertices, faces) if len(triangles) else pv.PolyData(vertices)
    for name, values in result.point_attributes.items():
        mesh.point_data[name] = np.asarray(values)
    return mesh


def shepard_grid_2d(x, volume, values, kernel, h, spacing, margin=None):
    """The Shepard colour c = sum_j V_j W(|x - x_j|, h) and the sums sum_j V_j f_j W of every
    array f in ``values`` ({name: (n,) or (n, k)}) on a regular grid of ``spacing`` [m]
    covering the particles ``x`` (n, 2) [m] plus ``margin`` (default 2h + spacing). Returns
    (xs, ys, c[ny, nx], {name: sum[ny, nx, ...]})."""
    support = 2.0 * h
    margin = support + spacing if margin is None else margin
    low = x.min(axis=0) - margin
    counts = np.ceil((x.max(axis=0) + margin - low) / spacing).astype(int) + 1
    xs, ys = low[0] + spacing * np.arange(counts[0]), low[1] + spacing * np.arange(counts[1])
    norm = kernel_normalisation(kernel, 2, h)
    shape = np.vectorize(lambda q: kernel_shape_host(kernel, q), otypes=[np.float64])
    # W on a fine table of q (linear interpolation: far below the grid's own error)
    q_table = np.linspace(0.0, 2.0, 2001)
    w_table = norm * shape(q_table)
    base = np.floor((x - low) / spacing).astype(int)
    reach = int(np.ceil(support / spacing)) + 1
    colour = np.zeros(counts[1] * counts[0])
    sums = {
        name: np.zeros((counts[1] * counts[0],) + np.shape(v)[1:]) for name, v in values.items()
    }
    for di in range(-reach + 1, reach + 1):
        for dj in range(-reach + 1, reach + 1):
            i, j = base[:, 0] + di, base[:, 1] + dj
            r = np.hypot(
                xs[np.clip(i, 0, counts[0] - 1)] - x[:, 0],
                ys[np.clip(j, 0, counts[1] - 1)] - x[:, 1],
            )
            near = (r < support) & (i >= 0) & (i < counts[0]) & (j >= 0) & (j < counts[1])
            if not near.any():
                continue
            node = j[near] * counts[0] + i[near]
            weight = volume[near] * np.interp(r[near] / h, q_table, w_table)
            colour += np.bincount(node, weight, minlength=colour.size)
            for name, value in values.items():
                value = np.asarray(value)[near]
                if value.ndim == 1:
                    sums[name] += np.bincount(node, weight * value, minlength=colour.size)
                else:
                    for k in range(value.shape[1]):
                        sums[name][:, k] += np.bincount(
                            node, weight * value[:, k], minlength=colour.size
                        )
    shaped = {name: s.reshape((counts[1], counts[0]) + s.shape[1:]) for name, s in sums.items()}
    return xs, ys, colour.reshape(counts[1], counts[0]), shaped


def surface_line_2d(fields, dx, rest_density, kernel, h, spacing, iso=0.5, attributes=True):
    """The free-surface line of 2D fluid particles ``fields`` (x (n, 2) [m], rho [kg/m^3] and,
    with ``attributes``, p [Pa] and v [m/s]): the ``iso`` contour of the Shepard colour
    c = sum_j V_j W(|x - x_j|, h), V_j = rho0 dx^2 / rho_j, sampled every ``spacing`` [m];
    a pyvista PolyData of polylines (z = 0) with p, v, rho Shepard-interpolated onto its
    points (sum_j V_j f_j W / c) where ``attributes``."""
    import contourpy
    import pyvista as pv

    x = np.asarray(fields["x"], dtype=np.float64)
    if len(x) == 0:
        return pv.PolyData()
    rho = np.asarray(fields["rho"], dtype=np.float64)
    volume = rest_density * dx * dx / rho
    values = {}
    if attributes:
        values = {
            "p": np.asarray(fields["p"], dtype=np.float64),
            "v": np.asarray(fields["v"], dtype=np.float64),
            "rho": rho,
        }
    xs, ys, colour, sums = shepard_grid_2d(x, volume, values, kernel, h, spacing)
    generator = contourpy.contour_generator(xs, ys, colour, line_type="Separate")
    lines = [line for line in generator.lines(iso) if len(line) >= 2]
    if not lines:
        return pv.PolyData()
    points = np.concatenate(lines)
    cells, start = [], 0
    for line in lines:
        cells += [len(line), *range(start, start + len(line))]
        start += len(line)
    mesh = pv.PolyData(np.column_stack([points, np.zeros(len(points))]), lines=np.array(cells))
    if attributes:
        # bilinear interpolation of the grid's sums at the line's points, then Shepard's ratio
        weight = _bilinear(xs, ys, colour, points)
        for name, grid in sums.items():
            value = _bilinear(xs, ys, grid, points)
            ratio = value / np.maximum(weight, 1e-300).reshape((-1,) + (1,) * (value.ndim - 1))
            if name == "v":
                ratio = np.column_stack([ratio, np.zeros(len(ratio))])
            mesh.point_data[name] = ratio
    return mesh


def _bilinear(xs, ys, grid, points) -> np.ndarray:
    """``grid`` [ny, nx, ...] on the regular nodes (xs, ys), bilinearly at ``points`` (m, 2)."""
    spacing_x, spacing_y = xs[1] - xs[0], ys[1] - ys[0]
    fx = np.clip((points[:, 0] - xs[0]) / spacing_x, 0.0, len(xs) - 1.000001)
    fy = np.clip((points[:, 1] - ys[0]) / spacing_y, 0.0, len(ys) - 1.000001)
    i, j = fx.astype(int), fy.astype(int)
    a, b = fx - i, fy - j
    extra = (1,) * (grid.ndim - 2)
    a, b = a.reshape((-1,) + extra), b.reshape((-1,) + extra)
    return (
        (1 - a) * (1 - b) * grid[j, i]
        + a * (1 - b) * grid[j, i + 1]
        + (1 - a) * b * grid[j + 1, i]
        + a * b * grid[j + 1, i + 1]
    )


def _save_atomic(mesh, file: Path) -> None:
    """Write a pyvista mesh to ``file`` through a hidden sibling and a rename, so that no
    reader ever sees half a file."""
    partial = file.with_name(f".{file.stem}.partial{file.suffix}")
    try:
        if file.suffix == ".ply" and mesh.n_points == 0:  # (VTK's PLY writer refuses these)
            partial.write_text(EMPTY_PLY)
        else:
            mesh.save(partial)
        os.replace(partial, file)
    finally:
        if partial.exists():
            partial.unlink()
