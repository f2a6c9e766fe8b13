"""Display geometry of the planner: colours, sizes and the meshes to draw.

Nothing here is mechanics: it turns the solver's frozen results (points,
normals, cone edge vectors, forces) into vertices and segments for the viewer.
All drawing happens in the object frame under the ``/object`` scene node, whose
pose is ``app.state.pose.Pose`` (x_world = rotation @ x_object + position).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray

from app.state.fingertips import GRAB_RADIUS

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
Color = tuple[int, int, int]

# --------------------------------------------------------------------- colours

POSITION_COLOR: Color = (31, 119, 180)  # blue
FORCE_COLOR: Color = (240, 128, 20)  # orange
UNSTABLE_COLOR: Color = (200, 30, 45)  # red: no stable combination
STATIC_COLOR: Color = (44, 160, 44)  # green: static contact's cone
SLIDING_COLOR: Color = (200, 40, 160)  # magenta: a sliding contact's edge c'
DROPPED_COLOR: Color = (170, 170, 170)  # grey: dropped contact
NOMINAL_COLOR: Color = (35, 35, 35)  # near black: nominal forces
MOTION_COLOR: Color = (100, 60, 200)  # violet: desired motion
GRAVITY_COLOR: Color = (140, 86, 75)  # brown
OBJECT_COLOR: Color = (176, 190, 208)
#: The object is see-through (the cones and the centre of mass inside show), but opaque while the
#: stability map is painted on it (the discs of the faces behind would show through).
OBJECT_OPACITY = 0.4
EDGE_COLOR: Color = (70, 80, 95)
FMAX_COLOR: Color = (150, 150, 150)
UNREACHABLE_COLOR: Color = (20, 20, 20)  # near black: the cross on a fingertip no hand can reach
PREVIEW_COLOR: Color = (0, 220, 255)  # bright cyan: a placement previewed from the Map folder (no mode's colour)


def hex_color(c: Color) -> str:
    """Return ``#rrggbb`` of an RGB colour."""
    return "#{:02x}{:02x}{:02x}".format(*c)


# --------------------------------------------------------------------- sizes


@dataclass(frozen=True)
class Sizes:
    """Display sizes [m], all relative to the object's extent ``L``."""

    L: float

    @property
    def finger_radius(self) -> float:
        """Radius of a fingertip sphere (``app.state.fingertips.GRAB_RADIUS`` x L)."""
        return GRAB_RADIUS * self.L

    @property
    def contact_radius(self) -> float:
        """Radius of an environment contact's dot."""
        return 0.028 * self.L

    @property
    def cone(self) -> float:
        """Length of a friction cone."""
        return 0.32 * self.L

    @property
    def command(self) -> float:
        """Length of a commanded force of f_max (the grey bar)."""
        return 0.6 * self.L

    @property
    def shaft(self) -> float:
        """Shaft radius of an arrow."""
        return 0.012 * self.L

    @property
    def head_radius(self) -> float:
        """Head radius of an arrow."""
        return 0.032 * self.L

    @property
    def head_length(self) -> float:
        """Head length of an arrow."""
        return 0.07 * self.L


def nice_step(x: float) -> float:
    """Return the 1-2-5 number at or below ``x`` (a grid's cell size)."""
    e = 10.0 ** math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * e <= x:
            return m * e
    return e


# --------------------------------------------------------------------- meshes


def cone_mesh(apex: FloatArray, edges: FloatArray, length: float) -> tuple[FloatArray, IntArray]:
    """Build a polyhedral cone: apex plus ``length`` along each edge vector ``edges : (3, k)``, k >= 3.

    Returns (vertices (k+1, 3), faces): the k side triangles and a cap.
    """
    k = edges.shape[1]
    rim = apex[None, :] + length * edges.T
    verts = np.vstack([apex[None, :], rim])
    sides = [[0, 1 + j, 1 + (j + 1) % k] for j in range(k)]
    cap = [[1, 1 + (j + 1) % k, 1 + j] for j in range(1, k - 1)]
    return verts, np.array(sides + cap, dtype=np.int64)


def feature_edges(vertices: FloatArray, faces: IntArray, angle_deg: float = 1.0) -> FloatArray:
    """Segments (E, 2, 3) of the mesh edges where the surface bends (and open edges)."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    adj = mesh.face_adjacency_edges
    sharp = adj[mesh.face_adjacency_angles > math.radians(angle_deg)]
    if len(sharp) == 0:
        return np.zeros((0, 2, 3))
    return np.asarray(vertices)[sharp]


def facet_groups(vertices: FloatArray, faces: IntArray, max_groups: int = 48) -> list[IntArray]:
    """Group triangles into planar facets (a polyhedron) or at most ``max_groups`` patches by normal.

    A finely tessellated mesh gets the patches.

    The viewer draws each group as its own translucent node: three.js sorts
    translucent nodes by their centre, so a face in front is blended over
    what lies inside the object instead of hiding it.
    """
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    groups: list[IntArray] = [np.asarray(f, dtype=np.int64) for f in mesh.facets]
    used = np.zeros(len(faces), dtype=bool)
    for g in groups:
        used[g] = True
    groups += [np.array([i], dtype=np.int64) for i in np.flatnonzero(~used)]
    if len(groups) <= max_groups:
        return groups
    # Many facets: bin the triangles by the direction of their normal (26 directions of a cube).
    normals = np.asarray(mesh.face_normals)
    dirs = np.array(
        [(x, y, z) for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1) if (x, y, z) != (0, 0, 0)], dtype=float
    )
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    label = np.argmax(normals @ dirs.T, axis=1)
    return [np.flatnonzero(label == k) for k in range(len(dirs)) if np.any(label == k)]


def submesh(vertices: FloatArray, faces: IntArray, which: IntArray) -> tuple[FloatArray, IntArray]:
    """Return the triangles ``which`` of a mesh, with only the vertices they use."""
    f = np.asarray(faces)[which]
    used, inverse = np.unique(f.reshape(-1), return_inverse=True)
    return np.asarray(vertices)[used], inverse.reshape(-1, 3).astype(np.int64)


def cone_outline(apex: FloatArray, edges: FloatArray, length: float) -> FloatArray:
    """Segments (2k, 2, 3) of a polyhedral cone: apex to each rim point, and the rim."""
    rim = apex[None, :] + length * edges.T
    spokes = np.stack([np.repeat(apex[None, :], len(rim), axis=0), rim], axis=1)
    ring = np.stack([rim, np.roll(rim, -1, axis=0)], axis=1)
    return np.concatenate([spokes, ring], axis=0)


def perpendicular(v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors completing unit ``v`` to a right-handed basis (a, b, v)."""
    v = v / np.linalg.norm(v)
    ref = np.array([1.0, 0.0, 0.0]) if abs(v[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    a = np.cross(v, ref)
    a /= np.linalg.norm(a)
    b = np.cross(v, a)
    return a, b


def rotation_arc(
    centre: FloatArray, axis: FloatArray, radius: float, sweep_deg: float = 270.0, n: int = 24
) -> FloatArray:
    """Points (n, 3) of an arc about unit ``axis`` through ``centre``, turning right-handed."""
    a, b = perpendicular(axis)
    t = np.linspace(0.0, math.radians(sweep_deg), n)
    return centre[None, :] + radius * (np.cos(t)[:, None] * a[None, :] + np.sin(t)[:, None] * b[None, :])
