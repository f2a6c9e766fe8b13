"""How the Map layer looks: the colour scale, its bar with ticks, and the discs painted on each face.

The discs are drawn as images on each face (``/object/map/faces/F-T``), lying on
the face just outside it.  viser draws a scene image unlit and without tone
mapping (a basic material), and its pixels reach the screen as they are sent,
so a disc shows exactly the colour of the bar at its z.  Shaded meshes would
not: their per-instance colours are lit, tone mapped and taken as linear
values (dark viridis turned magenta).  An image lies inside its face only (``Sheet.tiles``): a transparent
corner hanging beyond it would hide what is drawn behind it later (the floor).

An image's pixel (row i, column j) lies at ``x = -W/2 + (j + 1/2) p``,
``y = -H/2 + (i + 1/2) p`` in its own frame (p the pixel size, W x H the
image's size); that frame's x, y are the face's axes ``u``, ``v`` and its z is
the outward normal.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from viser.transforms import SO3

from solver.mechanics.faces import Face, segment_distance

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Colour of discs where no combination is stable.
GREY = (150, 150, 150)
#: Viridis at 0, 0.25, 0.5, 0.75, 1.
STOPS = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], dtype=float)
#: How much of a disc's colour turns to white where its modes differ from the current ones.
PALE = 0.45
#: Where the colour bar's ticks are, as fractions of the z range.
TICKS = (0.0, 0.25, 0.5, 0.75, 1.0)
#: A disc's radius in pixels of its face's image (its edge is smoothed over one pixel) ...
DISC_PIXELS = 10.0
#: ... unless the face's image would be larger than this on its longer side.
MAX_SHEET_PIXELS = 512


def colormap(t: FloatArray) -> NDArray[np.uint8]:
    """(N,) values in [0, 1] -> (N, 3) viridis colours."""
    t = np.clip(np.asarray(t, dtype=float), 0.0, 1.0) * (len(STOPS) - 1)
    k = np.minimum(t.astype(int), len(STOPS) - 2)
    f = (t - k)[:, None]
    return np.asarray(np.round(STOPS[k] * (1 - f) + STOPS[k + 1] * f), dtype=np.uint8)


def disc_colors(
    z: FloatArray, modes: list[tuple[str, ...] | None], current: tuple[str, ...] | None, z_range: tuple[float, float]
) -> NDArray[np.uint8]:
    """(N, 3) colours: by z over ``z_range``, grey where z is NaN, pale where modes differ from ``current``."""
    lo, hi = z_range
    c = colormap((np.nan_to_num(z, nan=lo) - lo) / max(hi - lo, 1e-12)).astype(float)
    differs = np.array([m is not None and current is not None and m != current for m in modes], dtype=bool)
    c[differs] = c[differs] * (1 - PALE) + 255.0 * PALE
    c[np.isnan(z)] = GREY
    return np.asarray(np.round(c), dtype=np.uint8)


def colorbar_image(width: int = 256, height: int = 14) -> NDArray[np.uint8]:
    """Return the colour bar image (height, width, 3)."""
    row = colormap(np.linspace(0.0, 1.0, width))
    return np.repeat(row[None, :, :], height, axis=0)


def tick_values(lo: float, hi: float) -> list[float]:
    """Return z at the bar's ticks (0, 25, 50, 75 and 100 % of the range)."""
    return [lo + t * (hi - lo) for t in TICKS]


def tick_text(v: float) -> str:
    """Return a tick's label: 3 significant digits, never "-0"."""
    return f"{float(f'{v:.3g}') + 0.0:.3g}"


def colorbar_html(z_range: tuple[float, float] | None) -> str:
    """Return the colour bar (the same stops as ``colormap``, interpolated alike) and, with a range, its ticks."""
    stops = ", ".join(
        f"rgb({int(r)},{int(g)},{int(b)}) {100 * k / (len(STOPS) - 1):g}%" for k, (r, g, b) in enumerate(STOPS)
    )
    parts = [
        '<div style="margin:0.2em 0.6em 0.1em 0.6em;font-size:0.8em">',
        '<div style="display:flex;justify-content:space-between;color:#667"><span>z (stability)</span>'
        "<span>grey: no stable mode</span></div>",
        f'<div class="graspless-colorbar" style="height:14px;border-radius:2px;background:linear-gradient('
        f'to right, {stops})"></div>',
    ]
    if z_range is not None:
        parts.append('<div style="position:relative;height:2.2em">')
        for t, v in zip(TICKS, tick_values(*z_range), strict=True):
            shift = {0.0: "0%", 1.0: "-100%"}.get(t, "-50%")
            parts.append(
                f'<div class="graspless-tick" style="position:absolute;left:{100 * t:g}%;transform:translateX({shift});'
                f'text-align:center;line-height:1.1"><div style="width:1px;height:5px;background:#333;'
                f'margin:0 {"0 0 auto" if t == 1.0 else "auto" if t else "auto 0 0"}"></div>'
                f"{html.escape(tick_text(v))}</div>"
            )
        parts.append("</div>")
    parts.append("</div>")
    return "".join(parts)


def mode_letters(modes: tuple[str, ...] | None) -> str:
    """Return modes as the combination table writes them (``F P``); "none" without a stable mode."""
    if modes is None:
        return "none"
    return " ".join("F" if m == "force" else "P" for m in modes)


#: A face is cut into at most about this many strips of rows (a triangle: one tile per strip).
MAX_STRIPS = 48
#: A tile holds whole rows of pixels of its face: (first row, end row, first column, end column).
Tile = tuple[int, int, int, int]


@dataclass(frozen=True)
class Sheet:
    """Where one face's image of discs lies (object frame), which map points are on it, how it is cut.

    ``points``: indices into the map's points; ``pixels`` (k, 2): their (column, row) in the image.
    ``tiles``: rectangles of the image lying inside the face, together covering it (a rectangular
    face is one tile; a triangle is cut into strips, so that no transparent corner hangs beyond it).
    """

    face: int
    centre: FloatArray
    wxyz: FloatArray
    u: FloatArray
    v: FloatArray
    width: float
    height: float
    shape: tuple[int, int]
    points: IntArray
    pixels: FloatArray
    radius_px: float
    tiles: tuple[Tile, ...]

    def tile_place(self, tile: Tile) -> tuple[FloatArray, float, float]:
        """Return a tile's centre (object frame) and its width and height [m]."""
        i0, i1, j0, j1 = tile
        px = self.width / self.shape[1]
        x = -self.width / 2 + 0.5 * (j0 + j1) * px
        y = -self.height / 2 + 0.5 * (i0 + i1) * px
        return self.centre + x * self.u + y * self.v, (j1 - j0) * px, (i1 - i0) * px


def _axes(normal: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return unit u, v in the face's plane with u x v = ``normal``."""
    n = np.asarray(normal, float)
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(helper, n)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _frame(u: FloatArray, v: FloatArray, n: FloatArray) -> FloatArray:
    """Return the quaternion (w, x, y, z) of the frame with axes u, v, n."""
    return np.asarray(SO3.from_matrix(np.stack([u, v, n], axis=1)).wxyz, dtype=float)


def _inside(triangles_uv: FloatArray, pu: FloatArray, pv: FloatArray, eps: float) -> NDArray[np.bool_]:
    """Whether each point (pu, pv) lies in one of the triangles (k, 3, 2), within ``eps``."""
    inside = np.zeros(pu.shape, dtype=bool)
    for a, b, c in triangles_uv:
        e = [(b, a), (c, b), (a, c)]
        sides = [(q[0] - p[0]) * (pv - p[1]) - (q[1] - p[1]) * (pu - p[0]) for q, p in e]
        area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        sign = 1.0 if area >= 0 else -1.0
        inside |= np.all([sign * sd >= -eps for sd in sides], axis=0)
    return inside


def _tiles(mask: NDArray[np.bool_], strip: int) -> tuple[Tile, ...]:
    """Cut the True pixels into rectangles: per strip of rows, the runs of columns inside on all of them.

    A run continuing one of the strip above (same columns) extends that rectangle.
    """
    used = np.flatnonzero(mask.any(axis=1))
    if len(used) == 0:
        return ()
    first, end = int(used[0]), int(used[-1]) + 1
    done: list[list[int]] = []
    open_: dict[tuple[int, int], list[int]] = {}
    for i0 in range(first, end, strip):
        i1 = min(i0 + strip, end)
        full = np.concatenate([[False], mask[i0:i1].all(axis=0), [False]])
        edges = np.flatnonzero(np.diff(full.astype(np.int8)))
        runs = list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))
        now: dict[tuple[int, int], list[int]] = {}
        for j0, j1 in runs:
            rect = open_.pop((j0, j1), None)
            if rect is None:
                rect = [i0, i1, j0, j1]
                done.append(rect)
            rect[1] = i1
            now[(j0, j1)] = rect
        open_ = now
    return tuple((a, b, c, d) for a, b, c, d in done)


def sheets(faces: Sequence[Face], points: FloatArray, face_of: IntArray, radius: float, lift: float) -> list[Sheet]:
    """Return one sheet per face holding map points: the face's extent, ``lift`` outside it."""
    out = []
    for f in sorted({int(k) for k in face_of}):
        face = faces[f]
        n = np.asarray(face.normal, float)
        u, v = _axes(n)
        plane = np.stack([u, v], axis=1)
        corners = face.triangles.reshape(-1, 3)
        origin = corners[0]
        uv = (corners - origin) @ plane
        lo, hi = uv.min(axis=0), uv.max(axis=0)
        px = max(radius / DISC_PIXELS, float(np.max(hi - lo)) / MAX_SHEET_PIXELS)
        cols, rows = (math.ceil(float(s) / px) for s in hi - lo)
        width, height = cols * px, rows * px
        mid = lo + np.array([width, height]) / 2.0
        centre = origin + mid[0] * u + mid[1] * v + lift * n
        idx = np.flatnonzero(face_of == f)
        pixels = ((points[idx] - origin) @ plane - lo) / px - 0.5
        jj, ii = np.meshgrid(np.arange(cols), np.arange(rows))
        tri_uv = (face.triangles - origin) @ plane
        pu, pv = lo[0] + (jj + 0.5) * px, lo[1] + (ii + 0.5) * px
        mask = _inside(tri_uv, pu, pv, 1e-9 * px)  # pixels whose whole square is on the face:
        on = origin + pu.reshape(-1, 1) * u + pv.reshape(-1, 1) * v
        mask &= (segment_distance(on, face.edges) >= math.sqrt(0.5) * px).reshape(mask.shape)
        tiles = _tiles(mask, max(2, math.ceil(0.5 * radius / px), math.ceil(rows / MAX_STRIPS)))
        out.append(
            Sheet(f, centre, _frame(u, v, n), u, v, width, height, (rows, cols), idx, pixels, radius / px, tiles)
        )
    return out


def sheet_image(sheet: Sheet, colors: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """Return the (rows, cols, 4) image of a sheet's discs, ``colors`` (N, 3) by map point.

    Around each disc the colour reaches a little beyond its edge (alpha 0 there), so the texture's
    smoothing never darkens a disc's rim.
    """
    rows, cols = sheet.shape
    img = np.zeros((rows, cols, 4), dtype=np.uint8)
    own = colors[sheet.points]
    r = sheet.radius_px
    reach = math.ceil(r + 2.0)
    for (cx, cy), c in zip(sheet.pixels, own, strict=True):
        j0, j1 = max(int(cx) - reach, 0), min(int(cx) + reach + 1, cols)
        i0, i1 = max(int(cy) - reach, 0), min(int(cy) + reach + 1, rows)
        if j0 >= j1 or i0 >= i1:
            continue
        jj, ii = np.meshgrid(np.arange(j0, j1), np.arange(i0, i1))
        d = np.hypot(jj - cx, ii - cy)
        alpha = np.asarray(np.round(255.0 * np.clip(r - d + 0.5, 0.0, 1.0)), dtype=np.uint8)
        block = img[i0:i1, j0:j1]
        block[(d <= r + 2.0) & (alpha >= block[..., 3]), :3] = c  # this disc's colour where it is the more opaque
        block[..., 3] = np.maximum(block[..., 3], alpha)
    return img


__all__ = [
    "GREY",
    "PALE",
    "STOPS",
    "TICKS",
    "Sheet",
    "Tile",
    "colorbar_html",
    "colorbar_image",
    "colormap",
    "disc_colors",
    "mode_letters",
    "sheet_image",
    "sheets",
    "tick_text",
    "tick_values",
]
