"""Meshes for the field solver: cell complexes cut into simplices, generators, checks."""
import numpy as np
import pytest

import cellnet
from continuum import meshes


@pytest.mark.parametrize("build", [
    lambda: cellnet.hex_lattice(5, 4),
    lambda: cellnet.square_lattice(3, 4, spacing=0.5),
    lambda: cellnet.voronoi_tissue(30, periodic=False, seed=1),
    lambda: cellnet.voronoi_tissue(15, box=(1.0, 1.0, 1.0), periodic=False, seed=2),
    lambda: cellnet.cubic_lattice(2, 3, 2),
])
@pytest.mark.parametrize("refinements", [0, 1])
def test_cell_complex_mesh_fills_each_cell(build, refinements):
    """Every element lies in one cell and the elements of a cell fill exactly its volume;
    the mesh is conforming (each interior facet shared by two elements, so the boundary
    facets' measure is the tissue's outer area)."""
    net = build()
    mesh, owner = meshes.from_cell_complex(net, refinements=refinements)
    vol = np.abs(meshes.element_volumes(mesh))
    per_cell = np.bincount(owner, weights=vol, minlength=net.n_cells)
    assert np.allclose(per_cell, net.volume, rtol=1e-12, atol=1e-14)
    centroid = mesh.p[:, mesh.t].mean(axis=1).T
    # elements of a cell sit closer to that cell's generator than to most others
    assert np.mean(np.argmin(np.linalg.norm(centroid[:, None] - net.position[None], axis=2),
                             axis=1) == owner) > 0.8
    b = mesh.boundary_facets()
    p = mesh.p[:, mesh.facets[:, b]]
    if net.dim == 2:
        outline = np.sum(np.linalg.norm(p[:, 1] - p[:, 0], axis=0))
    else:
        outline = np.sum(np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0],
                                                 axis=0), axis=0)) / 2
    assert outline == pytest.approx(net.outer_area.sum(), rel=1e-12)


def test_cell_complex_mesh_refuses_what_it_cannot_cut():
    with pytest.raises(ValueError, match="periodic"):
        meshes.from_cell_complex(cellnet.square_lattice(3, 3, periodic=True))
    with pytest.raises(ValueError, match="geometry: expected"):
        meshes.from_cell_complex(cellnet.from_networkx(cellnet.chain(3).to_networkx()))
    with pytest.raises(ValueError, match="refinements"):
        meshes.from_cell_complex(cellnet.square_lattice(2, 2), refinements=-1)


def test_generators_name_their_boundary_parts():
    r = meshes.rectangle([0, 1, 2], [0, 1])
    assert set(r.boundaries) == {"left", "right", "bottom", "top"}
    assert np.allclose(r.p[0, r.facets[:, r.boundaries["right"]]], 2.0)
    b = meshes.box([0, 1], [0, 1], [0, 2])
    assert np.allclose(b.p[2, b.facets[:, b.boundaries["back"]]], 2.0)
    d = meshes.disc(2.0, refinements=2)
    rim = d.facets[:, d.boundaries["rim"]].ravel()
    assert np.allclose(np.hypot(*d.p[:, rim]), 2.0)
    assert meshes.mesh_size(r) == pytest.approx(np.sqrt(2))
    with pytest.raises(ValueError, match="x: grid lines"):
        meshes.rectangle([0, 0], [0, 1])
    with pytest.raises(ValueError, match="radius"):
        meshes.disc(-1.0)
