"""HDF5 recorder: one file per run, flushed after every frame so a crash loses nothing written.

Layout:
  /            attrs: scene (JSON), warpsph_version, warp_version, device, precision, dim,
               particle_count, created
  /frames/NNNNNN   attrs: time [s], step; datasets x [m], v [m/s], rho [kg/m^3], p [Pa],
               id, body (-1 fluid, -2 lost, k = scene.bodies[k]) in particle-id order
  /series/force/NAME   (rows, 1 + dim): t [s], F [N] (per unit depth in 2D) on structure NAME
"""

from __future__ import annotations

import datetime
import json

import h5py
import numpy as np
import warp as wp

from . import __version__


class Recorder:
    def __init__(self, path, scene, device: str, particle_count: int, force_bodies: list):
        self.path = path
        self.file = h5py.File(path, "w")
        attrs = self.file.attrs
        attrs["scene"] = scene.to_json()
        attrs["warpsph_version"] = __version__
        attrs["warp_version"] = wp.config.version
        attrs["device"] = device
        attrs["precision"] = scene.precision
        attrs["dim"] = scene.dim
        attrs["particle_count"] = particle_count
        attrs["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat()
        attrs["body_names"] = json.dumps([b.name for b in scene.bodies])
        self.frames = self.file.create_group("frames")
        self.frame_count = 0
        self.forces = {}
        if force_bodies:
            group = self.file.create_group("series/force")
            for name in force_bodies:
                self.forces[name] = group.create_dataset(
                    name,
                    shape=(0, 1 + scene.dim),
                    maxshape=(None, 1 + scene.dim),
                    dtype="f8",
                    chunks=(1024, 1 + scene.dim),
                )
        self.file.flush()

    def write_frame(self, time: float, step: int, fields: dict) -> None:
        group = self.frames.create_group(f"{self.frame_count:06d}")
        group.attrs["time"] = time
        group.attrs["step"] = step
        for name, values in fields.items():
            group.create_dataset(name, data=values)
        self.frame_count += 1
        self.file.flush()

    def append_forces(self, times: np.ndarray, forces: np.ndarray) -> None:
        """forces: (rows, bodies, dim) in the order of the recorded bodies."""
        for k, dataset in enumerate(self.forces.values()):
            rows = np.column_stack([times, forces[:, k, :]])
            start = dataset.shape[0]
            dataset.resize(start + len(rows), axis=0)
            dataset[start:] = rows

    def write_summary(self, summary: dict) -> None:
        self.file.attrs["summary"] = json.dumps(summary)
        self.file.flush()

    def close(self) -> None:
        self.file.close()
