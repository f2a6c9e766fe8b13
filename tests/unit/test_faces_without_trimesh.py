"""The object's planar faces found without trimesh where every fold is plainly flat or bent: trimesh's facets."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import solver
from solver.mechanics import faces as F
from solver.mechanics.geometry import body_from_mesh
from tests.helpers import ROOT, SCENARIOS


def _trimesh_facets(body: solver.mechanics.geometry.Body) -> list[list[int]]:
    mesh = trimesh.Trimesh(body.vertices, body.faces, process=False)
    return [np.asarray(f).tolist() for f in mesh.facets]  # in trimesh's order, within each face too


def _meshes() -> list[trimesh.Trimesh]:
    rng = np.random.default_rng(0)
    wedge = trimesh.load(ROOT / "assets" / "meshes" / "wedge.stl")
    assert isinstance(wedge, trimesh.Trimesh)
    out = [wedge]
    out += [trimesh.convex.convex_hull(rng.normal(size=(8 + k, 3))) for k in range(12)]
    out += [trimesh.creation.box((1, 2, 3)), trimesh.creation.icosphere(1)]
    out += [trimesh.creation.cylinder(0.1, 0.3, sections=12)]
    out += [trimesh.creation.cylinder(0.1, 0.3, sections=200), trimesh.creation.annulus(0.1, 0.2, 0.1)]
    return out


@pytest.mark.parametrize("k", range(18))
def test_plain_facets_are_trimesh_s(k: int) -> None:
    body = body_from_mesh(_meshes()[k], 1.0)
    groups = F._plain_facets(body)
    if groups is not None:
        assert [g.tolist() for g in groups] == _trimesh_facets(body)  # the triangles' order decides the sampling


def test_the_fast_path_is_taken_for_boxes_and_pyramids_and_left_for_fine_folds() -> None:
    for name in ("ex1-pinch", "ex2-pinch", "ex3-pinch-x"):
        body = solver.load_scenario(SCENARIOS / f"{name}.json").body
        groups = F._plain_facets(body)
        assert groups is not None and [g.tolist() for g in groups] == _trimesh_facets(body)
    fine = body_from_mesh(trimesh.creation.cylinder(0.1, 0.3, sections=200), 1.0)  # folds of 1.8 degrees
    assert F._plain_facets(fine) is None
    assert len(F.faces_of(fine)) == 2 + 200  # trimesh's rule: the two caps, each side panel alone
