"""Particle generation on a lattice of spacing dx (cell-centred, so a box of n dx holds n rows).

Shapes return particle positions [m] as an (n, dim) float64 array. The up axis is the last one.
Each shape checks itself with ``validate(prefix, scene)``, the signature of every scene option
object (``options.py``): ``prefix`` is its option path (``"bodies[1].shape"``). ``Mesh`` makes
a shape of a closed triangle-mesh file (STL, OBJ, PLY; trimesh, the optional extra ``mesh``).
"""

from __future__ import annotations

import hashlib
import os
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .errors import require
from .options import finite, finite_vector, path, require_vector

if TYPE_CHECKING:
    from .scene import Scene


def lattice_axes(lo, hi, dx: float) -> list:
    """Per axis, the coordinates lo + (i + 1/2) dx, i = 0 .. floor((hi - lo) / dx) - 1, of the
    cell-centred lattice filling the box [lo, hi]."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    counts = np.floor((hi - lo) / dx + 1e-6).astype(int)
    return [lo[k] + (np.arange(counts[k]) + 0.5) * dx for k in range(len(lo))]


def lattice(lo, hi, dx: float) -> np.ndarray:
    """Cell-centred lattice filling the box [lo, hi]: points lo + (i + 1/2) dx (the first axis
    slowest, the last fastest)."""
    grids = np.meshgrid(*lattice_axes(lo, hi, dx), indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


class Shape:
    lo: tuple
    hi: tuple

    def validate(self, prefix: str, scene: Scene) -> None:
        """The box [lo, hi]: ``dim`` finite numbers each, lo < hi on every axis."""
        dim = scene.dim
        require(
            finite_vector(self.lo, dim)
            and finite_vector(self.hi, dim)
            and all(a < b for a, b in zip(self.lo, self.hi)),
            prefix,
            (self.lo, self.hi),
            f"lo < hi with {dim} finite numbers each (m)",
        )

    def points(self, dx: float, layers: int) -> np.ndarray:
        raise NotImplementedError

    two_sided = False
    """Whether fluid may wet both faces of this wall (a thin plate): then each of its particles
    carries one Adami state per side with ``Formulation.one_sided_plates`` (``mid_plane``)."""

    def mid_plane(self, points: np.ndarray, dx: float, layers: int):
        """(normals, offsets) of a two-sided wall's particles ``points``: the unit normal of the
        plane between its two faces and each particle's signed distance from it [m]."""
        raise NotImplementedError(f"{type(self).__name__} is not a two-sided wall")


@dataclass
class Box(Shape):
    """A box [lo, hi] filled with particles (fluid block or solid)."""

    lo: tuple
    hi: tuple

    def points(self, dx: float, layers: int) -> np.ndarray:
        return lattice(self.lo, self.hi, dx)


@dataclass
class Tank(Shape):
    """Wall layers (``layers`` of them, ceil(2h/dx) by default) around the inside [lo, hi]:
    bottom and sides, and the lid unless ``open_top``."""

    lo: tuple
    hi: tuple
    open_top: bool = True

    def points(self, dx: float, layers: int) -> np.ndarray:
        lo = np.asarray(self.lo, dtype=np.float64)
        hi = np.asarray(self.hi, dtype=np.float64)
        counts = np.floor((hi - lo) / dx + 1e-6)
        hi = lo + counts * dx  # the inside as the lattice sees it
        outer_lo = lo - layers * dx
        outer_hi = hi + layers * dx
        if self.open_top:
            outer_hi[-1] = hi[-1]
        pts = lattice(outer_lo, outer_hi, dx)
        inside = np.all((pts > lo) & (pts < hi), axis=1)
        return pts[~inside]


@dataclass
class Plate(Shape):
    """A vertical plate normal to x: ``layers`` particle rows from x = ``x`` towards +x,
    from ``bottom`` to ``top`` (and across ``lo``..``hi`` of the middle axis in 3D)."""

    x: float
    bottom: float
    top: float
    span: tuple | None = None

    @property
    def lo(self):
        return (self.x, *(() if self.span is None else (self.span[0],)), self.bottom)

    @property
    def hi(self):
        return (self.x + 1e-9, *(() if self.span is None else (self.span[1],)), self.top)

    def validate(self, prefix: str, scene: Scene) -> None:
        require(
            finite(self.bottom) and finite(self.top) and self.top > self.bottom,
            path(prefix, "top"),
            self.top,
            f"a height above bottom={self.bottom!r} m",
        )
        if scene.dim == 3:
            ok = finite_vector(self.span, 2) and self.span[0] < self.span[1]
        else:
            ok = self.span is None
        require(ok, path(prefix, "span"), self.span, "(lo, hi) in 3D, None in 2D")
        require(finite(self.x), path(prefix, "x"), self.x, "a finite number (m)")

    def points(self, dx: float, layers: int) -> np.ndarray:
        lo = np.asarray(self.lo, dtype=np.float64)
        hi = np.asarray(self.hi, dtype=np.float64)
        hi[0] = self.x + layers * dx
        return lattice(lo, hi, dx)

    two_sided = True

    def mid_plane(self, points: np.ndarray, dx: float, layers: int):
        """Normal +x; the mid-plane x = ``x`` + layers dx / 2 (its rows sit at offsets
        (k + 1/2 - layers/2) dx, k = 0 .. layers - 1)."""
        normals = np.zeros_like(points)
        normals[:, 0] = 1.0
        return normals, points[:, 0] - (self.x + 0.5 * layers * dx)


@dataclass
class SolidBox(Shape):
    """A solid box [lo, hi] (a column); ``hollow`` keeps only the ``layers`` outermost layers."""

    lo: tuple
    hi: tuple
    hollow: bool = True

    def points(self, dx: float, layers: int) -> np.ndarray:
        pts = lattice(self.lo, self.hi, dx)
        if not self.hollow:
            return pts
        depth = np.minimum(pts - np.asarray(self.lo), np.asarray(self.hi) - pts).min(axis=1)
        return pts[depth < layers * dx]


@dataclass
class Sphere(Shape):
    """A disc (2D) or ball (3D) of ``radius`` [m] about ``centre``, filled with lattice points
    (a fluid block, e.g. Monaghan's elliptical drop)."""

    centre: tuple
    radius: float

    @property
    def lo(self):
        return tuple(c - self.radius for c in self.centre)

    @property
    def hi(self):
        return tuple(c + self.radius for c in self.centre)

    def validate(self, prefix: str, scene: Scene) -> None:
        dim = scene.dim
        require_vector(self, "centre", prefix, dim, "m")
        require(
            finite(self.radius) and self.radius > 0,
            path(prefix, "radius"),
            self.radius,
            "a number > 0 m",
        )

    def points(self, dx: float, layers: int) -> np.ndarray:
        centre = np.asarray(self.centre, dtype=np.float64)
        counts = np.ceil(self.radius / dx)
        pts = lattice(centre - counts * dx, centre + counts * dx, dx)
        return pts[np.linalg.norm(pts - centre, axis=1) < self.radius]


MESH_SIDES = ("inside", "outside")
MESH_INSTALL = 'pip install -e ".[mesh]"'
"""How to get trimesh, which reads the files of ``Mesh`` (the optional extra ``mesh``)."""
_PAIRS_PER_PASS = 1 << 20
"""(triangle, lattice column) pairs the inside test holds at a time (its memory bound)."""


@dataclass
class Mesh(Shape):
    """A shape from a closed triangle-mesh file (STL, OBJ, PLY, OFF, GLB, ... whatever trimesh
    reads; ``pip install -e ".[mesh]"``), its vertices v (file units, z up) placed at
    x = scale v + offset [m]: ``scale`` [m per file unit] (0.001 for a file in mm), ``offset``
    [m] (x, y, z); a 2-number offset (x, z) makes it a 2D shape (below).

    ``side="inside"``: the lattice points inside the closed surface, a fluid volume or a solid
    obstacle; ``hollow`` keeps only its ``layers`` outermost layers, as SolidBox (default False
    here: a fluid volume is filled). ``side="outside"``: a container, the wall layers outside
    the surface, ``layers`` deep, as Tank puts them around its inside box; ``open_top``: none
    above the mesh's top (its highest vertex), the lid of a closed container mesh left open, as
    Tank.open_top.

    Lattice: cell-centred on the mesh's bounding box, points lo + (i + 1/2) dx: the lattice Box
    and SolidBox make for that box, so a box-shaped mesh gives their particles exactly, and
    Tank's for an inside of whole dx (Tank rounds its inside down to whole dx; the mesh keeps
    what its surface holds).

    Inside test: a vertical ray through each lattice column, and the parity of the faces it
    crosses (Jordan curve theorem); exact for a closed surface whatever its faces' winding. A
    ray through an edge or a vertex is resolved by one symbolic perturbation of the ray
    (Edelsbrunner & Muecke 1990, simulation of simplicity), each edge evaluated from its two
    endpoints in one canonical order, so that of two faces sharing an edge exactly one counts
    it. A lattice point within round-off of a face may fall either way: for a box-shaped mesh,
    only where an extent is within round-off of (n + 1/2) dx (its lower faces lie half a dx
    below the first points; an extent of whole dx puts the upper faces half a dx above the
    last).

    Layers: a point is in the wall layers when its depth, its Chebyshev (L-infinity) distance
    to the surface (the half-width of the smallest cube about it that meets a face), is less
    than ``layers`` dx, on the solid side for ``hollow`` and outside for side="outside": for a
    box exactly SolidBox's depth < layers dx (the distance to the nearest face) and Tank's
    layers (edges and corners included); a slanted or curved wall is at least ``layers`` dx
    thick along its normal (the Euclidean distance is never less), a full kernel support.

    2D (``offset`` (x, z)): the section of the scaled mesh by the plane y = ``section`` [m]
    (None: the middle of its y extent), in the scene's (x, z) plane.

    ``path`` is stored absolute, so that a restart or a post-processing step from another
    folder finds it; ``sha256``, the file's SHA-256 (taken from the file when the shape is made
    with ""), makes a scene read back from a run file refuse a mesh file changed since.
    """

    path: str
    scale: float = 1.0
    offset: tuple = (0.0, 0.0, 0.0)
    side: str = "inside"
    hollow: bool = False
    open_top: bool = False
    section: float | None = None
    sha256: str = ""

    def __post_init__(self):
        if isinstance(self.path, (str, os.PathLike)):
            self.path = os.path.abspath(os.path.expanduser(os.fspath(self.path)))
            if not self.sha256 and os.path.isfile(self.path):
                try:
                    self.sha256 = _file_sha256(self.path)
                except OSError:
                    pass  # validate names the unreadable file

    @classmethod
    def placed(cls, file, lo, scale: float = 1.0, **fields) -> Mesh:
        """The mesh of ``file`` scaled by ``scale`` and moved so that its bounding box's lower
        corner lies at ``lo`` [m]: (x, y, z), or (x, z) for a 2D section; ``fields``: the other
        fields (side, hollow, ...)."""
        file = os.path.abspath(os.path.expanduser(os.fspath(file)))
        require(finite(scale) and scale > 0, "scale", scale, "a number > 0 (m per file unit)")
        require(
            finite_vector(lo, 3) or finite_vector(lo, 2),
            "lo",
            lo,
            "3 finite numbers (x, y, z) [m], or 2 (x, z) for a 2D section",
        )
        low = scale * _read_mesh(file, "path")[0].min(axis=0)
        offset = np.asarray(lo, dtype=np.float64) - (low if len(lo) == 3 else low[[0, 2]])
        return cls(file, scale, tuple(float(v) for v in offset), **fields)

    # -- geometry ----------------------------------------------------------------------------
    def _vertices(self) -> np.ndarray:
        """The vertices as placed (V, 3) [m]: scale v + offset."""
        vertices = _read_mesh(self.path, "path")[0]
        offset = np.asarray(self.offset, dtype=np.float64)
        if len(offset) == 2:
            offset = np.array([offset[0], 0.0, offset[1]])
        return vertices * self.scale + offset

    def _triangles(self) -> np.ndarray:
        """The faces as placed (F, 3 corners, 3) [m]."""
        return self._vertices()[_read_mesh(self.path, "path")[1]]

    def _axes(self) -> list:
        """The axes of the shape's space: (0, 1, 2) in 3D, (0, 2) for a 2D section."""
        return [0, 1, 2] if len(self.offset) == 3 else [0, 2]

    @property
    def lo(self):
        return tuple(float(v) for v in self._vertices().min(axis=0)[self._axes()])

    @property
    def hi(self):
        return tuple(float(v) for v in self._vertices().max(axis=0)[self._axes()])

    def section_y(self) -> float:
        """The y [m] of a 2D section's plane (``section``, or the middle of the y extent)."""
        if self.section is not None:
            return float(self.section)
        y = self._vertices()[:, 1]
        return float(0.5 * (y.min() + y.max()))

    def _columns(self, axes: list) -> list:
        """The lattice ``axes`` as (x, y, z) coordinate arrays (a 2D section's y: its plane)."""
        return list(axes) if len(axes) == 3 else [axes[0], np.array([self.section_y()]), axes[1]]

    def points(self, dx: float, layers: int) -> np.ndarray:
        """The lattice points of the shape (see the class): inside the surface (all, or those
        less than ``layers`` dx deep where hollow), or its wall layers outside it; in the
        lattice's order (the first axis slowest), as Box, SolidBox and Tank give theirs."""
        lo = np.asarray(self.lo, dtype=np.float64)
        hi = np.asarray(self.hi, dtype=np.float64)
        if self.side == "inside":
            axes = lattice_axes(lo, hi, dx)
        else:  # Tank's lattice, from lo - layers dx: Tank's coordinates, bit for bit
            outer = lo - layers * dx
            counts = np.ceil((hi - lo) / dx - 1e-6).astype(int) + 1 + 2 * layers
            axes = lattice_axes(outer, outer + counts * dx, dx)
        columns = self._columns(axes)
        triangles = self._triangles()
        inside = _inside_columns(triangles, *columns)
        if self.side == "inside" and not self.hollow:
            keep = inside
        else:
            side = inside if self.side == "inside" else ~inside
            flat = len(axes) == 2
            keep = _near_surface(triangles, *columns, side, layers * dx, flat)
            if self.open_top:
                keep &= (columns[2] < hi[-1])[None, None, :]
        grids = np.meshgrid(*axes, indexing="ij")
        return np.stack([g.ravel() for g in grids], axis=1)[keep.ravel()]

    # -- checks ------------------------------------------------------------------------------
    def validate(self, prefix: str, scene: Scene) -> None:
        """The file (present, read by trimesh, a closed surface, unchanged since the scene was
        made where ``sha256`` is set), scale, offset (``dim`` numbers), side and its options,
        and in 2D the section's plane through the mesh."""
        dim = scene.dim
        file = path(prefix, "path")
        require(
            isinstance(self.path, str) and os.path.isfile(self.path),
            file,
            self.path,
            "an existing triangle-mesh file (STL, OBJ, PLY, ...)",
        )
        require(
            finite(self.scale) and self.scale > 0,
            path(prefix, "scale"),
            self.scale,
            "a number > 0 (m per file unit: 1 for a file in metres, 0.001 in mm)",
        )
        require(
            finite_vector(self.offset, dim),
            path(prefix, "offset"),
            self.offset,
            f"{dim} finite numbers ({'x, y, z' if dim == 3 else 'x, z'}) [m]",
        )
        require(
            self.side in MESH_SIDES,
            path(prefix, "side"),
            self.side,
            "inside (a fluid volume or a solid obstacle) or outside (a container's walls)",
        )
        require(
            isinstance(self.hollow, bool) and not (self.hollow and self.side != "inside"),
            path(prefix, "hollow"),
            self.hollow,
            "True or False, True with side='inside' only (a hollow solid)",
        )
        require(
            isinstance(self.open_top, bool) and not (self.open_top and self.side != "outside"),
            path(prefix, "open_top"),
            self.open_top,
            "True or False, True with side='outside' only (a container without lid)",
        )
        require(
            self.section is None if dim == 3 else self.section is None or finite(self.section),
            path(prefix, "section"),
            self.section,
            "None in 3D" if dim == 3 else "a number (the plane y = section, m) or None",
        )
        require(
            isinstance(self.sha256, str) and re.fullmatch(r"([0-9a-f]{64})?", self.sha256),
            path(prefix, "sha256"),
            self.sha256,
            "64 hex digits (the file's SHA-256) or '' (not checked)",
        )
        if self.sha256:
            now = _file_sha256(self.path)
            require(
                now == self.sha256,
                file,
                self.path,
                f"the mesh file the scene was made with (SHA-256 {self.sha256[:16]}...; this "
                f"file's is {now[:16]}...: it changed since)",
            )
        vertices, faces, open_edges = _read_mesh(self.path, file)
        require(len(faces) > 0, file, self.path, "a file with triangles (it has none)")
        require(
            open_edges == 0,
            file,
            self.path,
            f"a closed (watertight) surface: side={self.side!r} needs an inside; this one has "
            f"{open_edges} edges not shared by exactly two faces (holes, or edges of three)",
        )
        placed = self._vertices()
        require(
            bool(np.isfinite(placed).all()),
            file,
            self.path,
            "finite vertex coordinates (after scale and offset)",
        )
        if dim == 2:
            y = placed[:, 1]
            require(
                y.min() < self.section_y() < y.max(),
                path(prefix, "section"),
                self.section_y(),
                f"a plane y through the mesh: y in ({y.min():g}, {y.max():g}) m",
            )


def _file_sha256(file: str) -> str:
    """The SHA-256 (hex) of ``file``'s bytes, cached by path, size and modification time."""
    stat = os.stat(file)
    key = (file, stat.st_size, stat.st_mtime_ns)
    if key not in _DIGESTS:
        digest = hashlib.sha256()
        with open(file, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
        _DIGESTS[key] = digest.hexdigest()
    return _DIGESTS[key]


_DIGESTS: dict = {}
_MESHES: dict = {}


def _read_mesh(file: str, option: str):
    """(vertices (V, 3) float64 [file units], faces (F, 3), open edges) of the mesh ``file``,
    its coincident vertices merged (trimesh's processing), cached by path, size and
    modification time. Open edges: edges not shared by exactly two faces (0: closed)."""
    require(os.path.isfile(file), option, file, "an existing triangle-mesh file (STL, OBJ, ...)")
    stat = os.stat(file)
    key = (file, stat.st_size, stat.st_mtime_ns)
    if key not in _MESHES:
        try:
            import trimesh
        except ImportError:
            trimesh = None
        require(trimesh is not None, option, file, f"a mesh file read by trimesh: {MESH_INSTALL}")
        failure = ""
        try:
            mesh = trimesh.load(file, force="mesh")
            vertices = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
            faces = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
        except Exception as error:  # trimesh raises what its readers raise
            failure = f"{type(error).__name__}: {(str(error).splitlines() or [''])[0]}"
        require(not failure, option, file, f"a triangle-mesh file trimesh reads ({failure})")
        edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        uses = np.unique(edges, axis=0, return_counts=True)[1] if len(edges) else np.zeros(0)
        if len(_MESHES) >= 8:
            _MESHES.pop(next(iter(_MESHES)))
        _MESHES[key] = (vertices, faces, int(np.count_nonzero(uses != 2)))
    return _MESHES[key]


def _pair_batches(pairs: np.ndarray):
    """The (face, lattice point) pairs of every face (``pairs[f]`` of face f) in batches of
    about ``_PAIRS_PER_PASS``: yields (owner, local), each pair's face and its index among that
    face's pairs (a face with more pairs than a batch gets a batch of its own)."""
    total = np.cumsum(pairs)
    start = 0
    while start < len(pairs):
        done = total[start - 1] if start else 0
        stop = max(int(np.searchsorted(total, done + _PAIRS_PER_PASS, "right")), start + 1)
        face = np.arange(start, stop)
        start = stop
        count = pairs[face]
        if count.sum() == 0:
            continue
        owner = np.repeat(face, count)
        yield owner, np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)


def _near_surface(triangles, xs, ys, zs, candidates, reach: float, flat: bool) -> np.ndarray:
    """Whether each lattice point (xs[i], ys[j], zs[k]) where ``candidates`` (a boolean
    (nx, ny, nz) array) lies at a Chebyshev (L-infinity) distance < ``reach`` [m] from the
    surface of ``triangles`` (F, 3, 3): whether the cube of half-width ``reach`` about it
    meets a face; ``flat``: the square in its plane y = ys[j] (a 2D section), no cube.

    The distance of a point p to a triangle T is max over the 13 separating axes a of the
    triangle-box test (the 3 coordinate axes, T's normal, and the 9 products of a coordinate
    axis with an edge; Akenine-Moeller 2001) of gap_a / (w . |a|): gap_a the distance between
    p . a and T's interval on a, w the cube's half-widths per unit (1, 1, 1; (1, 0, 1) flat).
    The faces are taken one at a time with the lattice points of their bounding box grown by
    ``reach``."""
    nx, ny, nz = len(xs), len(ys), len(zs)
    near = np.zeros(nx * ny * nz, dtype=bool)
    wanted = candidates.ravel()
    if near.size == 0 or len(triangles) == 0 or not wanted.any():
        return near.reshape(nx, ny, nz)
    weight = np.array([1.0, 0.0, 1.0] if flat else [1.0, 1.0, 1.0])
    corner_low, corner_high = triangles.min(axis=1), triangles.max(axis=1)
    normal = _triangle_normal(triangles)
    ends = np.einsum("fcd,fd->fc", triangles, normal)
    normal_low, normal_high = ends.min(axis=1), ends.max(axis=1)
    normal_support = np.abs(normal) @ weight
    low, high = corner_low - reach * weight, corner_high + reach * weight
    first, size = [], []
    for axis, values in enumerate((xs, ys, zs)):
        begin = np.searchsorted(values, low[:, axis], "left")
        size.append(np.maximum(np.searchsorted(values, high[:, axis], "right") - begin, 0))
        first.append(begin)
    pairs = size[0] * size[1] * size[2]
    for owner, local in _pair_batches(pairs):
        local, k = np.divmod(local, size[2][owner])
        i, j = np.divmod(local, size[1][owner])
        i, j, k = i + first[0][owner], j + first[1][owner], k + first[2][owner]
        cell = (i * ny + j) * nz + k
        keep = wanted[cell] & ~near[cell]  # (a point found near needs no more tests)
        owner, cell, i, j, k = owner[keep], cell[keep], i[keep], j[keep], k[keep]
        point = np.column_stack([xs[i], ys[j], zs[k]])
        # the coordinate axes and the normal from per-face bounds, then the 9 edge axes
        within = np.ones(len(owner), dtype=bool)
        for m in range(3):
            gap = np.maximum(
                corner_low[owner, m] - point[:, m], point[:, m] - corner_high[owner, m]
            )
            within &= gap < reach if weight[m] else gap <= 0.0
        at = np.einsum("fd,fd->f", point, normal[owner])
        gap = np.maximum(normal_low[owner] - at, at - normal_high[owner])
        within &= np.where(
            normal_support[owner] > 0.0, gap < reach * normal_support[owner], gap <= 0.0
        )
        owner, cell, point = owner[within], cell[within], point[within]
        corners = triangles[owner]
        for axis in _EDGE_AXES:  # drop a pair once an axis puts it >= reach
            a = axis(corners)
            ends = np.einsum("fcd,fd->fc", corners, a)
            at = np.einsum("fd,fd->f", point, a)
            gap = np.maximum(ends.min(axis=1) - at, at - ends.max(axis=1))
            support = np.abs(a) @ weight
            within = np.where(support > 0.0, gap < reach * support, gap <= 0.0)
            cell, point, corners = cell[within], point[within], corners[within]
        near[cell] = True
    return near.reshape(nx, ny, nz)


def _triangle_normal(c: np.ndarray) -> np.ndarray:
    """The (unnormalised) normals of triangles with corners c (F, 3, 3)."""
    return np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 1])


def _edge_axis(m: int, e: int):
    return lambda c: np.cross(np.eye(3)[m], c[:, (e + 1) % 3] - c[:, e])


_EDGE_AXES = [_edge_axis(m, e) for m in range(3) for e in range(3)]
"""The 9 edge axes of the triangle-box separation test (coordinate axis m x edge e), as
functions of the triangles' corners (F, 3, 3) giving (F, 3); the other 4 (the coordinate axes
and the normal) ``_near_surface`` takes from per-face bounds."""


def _edge_side(u: np.ndarray, v: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """The side (+1 / -1) of the points (px, py) of the directed edges u -> v (projected on
    x, y): the sign of (v - u) x (p - u), never 0. Evaluated from the endpoints in canonical
    (lexicographic) order and negated for the other direction, so an edge shared by two faces
    gets the opposite answer from each, bit for bit; on the edge's line, the side of the point
    moved by (eps, eps^2) (simulation of simplicity: the sign of -(v_y - u_y), else of
    v_x - u_x)."""
    swap = (u[:, 0] > v[:, 0]) | ((u[:, 0] == v[:, 0]) & (u[:, 1] > v[:, 1]))
    ax, ay = np.where(swap, v[:, 0], u[:, 0]), np.where(swap, v[:, 1], u[:, 1])
    bx, by = np.where(swap, u[:, 0], v[:, 0]), np.where(swap, u[:, 1], v[:, 1])
    cross = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    tie = np.where(by != ay, ay - by, bx - ax)
    side = np.sign(np.where(cross != 0.0, cross, tie))
    return np.where(swap, -side, side)


def _inside_columns(triangles: np.ndarray, xs, ys, zs) -> np.ndarray:
    """Whether each lattice point (xs[i], ys[j], zs[k]) (each axis ascending) lies inside the
    closed surface of ``triangles`` (F, 3, 3): for each column (i, j), the heights where the
    vertical ray crosses a face, sorted; the points between the 1st and 2nd, 3rd and 4th, ...
    are inside (parity). A face whose projection on x, y has no area is never crossed (the
    perturbed ray misses it). Returns a boolean (nx, ny, nz) array."""
    xs, ys, zs = (np.asarray(a, dtype=np.float64) for a in (xs, ys, zs))
    nx, ny, nz = len(xs), len(ys), len(zs)
    inside = np.zeros((nx, ny, nz), dtype=bool)
    if inside.size == 0 or len(triangles) == 0:
        return inside
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    keep = area != 0.0
    triangles, area = triangles[keep], area[keep]
    low, high = triangles[:, :, :2].min(axis=1), triangles[:, :, :2].max(axis=1)
    i0 = np.maximum(np.searchsorted(xs, low[:, 0], "left") - 1, 0)
    i1 = np.minimum(np.searchsorted(xs, high[:, 0], "right") + 1, nx)
    j0 = np.maximum(np.searchsorted(ys, low[:, 1], "left") - 1, 0)
    j1 = np.minimum(np.searchsorted(ys, high[:, 1], "right") + 1, ny)
    width = np.maximum(j1 - j0, 0)
    pairs = np.maximum(i1 - i0, 0) * width
    columns, heights = [], []
    for owner, local in _pair_batches(pairs):
        i = i0[owner] + local // width[owner]
        j = j0[owner] + local % width[owner]
        px, py = xs[i], ys[j]
        ta, tb, tc = (triangles[owner, k] for k in range(3))
        s1, s2, s3 = (
            _edge_side(ta, tb, px, py),
            _edge_side(tb, tc, px, py),
            _edge_side(tc, ta, px, py),
        )
        crossed = (s1 == s2) & (s2 == s3)
        owner, i, j, px, py, ta = (
            owner[crossed],
            i[crossed],
            j[crossed],
            px[crossed],
            py[crossed],
            ta[crossed],
        )
        tb, tc = tb[crossed], tc[crossed]
        normal_x = (tb[:, 1] - ta[:, 1]) * (tc[:, 2] - ta[:, 2]) - (tb[:, 2] - ta[:, 2]) * (
            tc[:, 1] - ta[:, 1]
        )
        normal_y = (tb[:, 2] - ta[:, 2]) * (tc[:, 0] - ta[:, 0]) - (tb[:, 0] - ta[:, 0]) * (
            tc[:, 2] - ta[:, 2]
        )
        heights.append(
            ta[:, 2] - (normal_x * (px - ta[:, 0]) + normal_y * (py - ta[:, 1])) / area[owner]
        )
        columns.append(i * ny + j)
    if not columns:
        return inside
    column, height = np.concatenate(columns), np.concatenate(heights)
    order = np.lexsort((height, column))
    column, height = column[order], height[order]
    first, count = np.unique(column, return_index=True, return_counts=True)[1:]
    rank = np.arange(len(column)) - np.repeat(first, count)
    entry = np.flatnonzero((rank % 2 == 0) & (rank + 1 < np.repeat(count, count)))
    k0 = np.searchsorted(zs, height[entry], "right")  # first point above the entry
    k1 = np.searchsorted(zs, height[entry + 1], "left")  # first point at or above the exit
    fill = k1 > k0
    flips = np.zeros((nx * ny, nz + 1), dtype=np.int8)
    np.add.at(flips, (column[entry][fill], k0[fill]), 1)
    np.add.at(flips, (column[entry][fill], k1[fill]), -1)
    return (np.cumsum(flips, axis=1, dtype=np.int8)[:, :nz] > 0).reshape(nx, ny, nz)


SHAPES = (Box, Tank, Plate, SolidBox, Sphere, Mesh)
