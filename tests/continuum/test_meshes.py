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


# --- issue 23 S6-S8: cracked meshes, unused vertices, conflicting corners, pieces ---------

def _grid():
    m = meshes.rectangle(np.linspace(0, 1, 5), np.linspace(0, 1, 5))
    return m.p.T.copy(), m.t.T.copy()


def _cracked():
    """The unit square cut along x = 0.5: the elements right of it get their own copies of
    the five vertices on the line (the same positions), so no element joins the halves."""
    p, t = _grid()
    on_line = np.flatnonzero(p[:, 0] == 0.5)
    copy = {int(v): p.shape[0] + k for k, v in enumerate(on_line)}
    right = p[t].mean(axis=1)[:, 0] > 0.5
    t = t.copy()
    t[right] = [[copy.get(int(v), int(v)) for v in e] for e in t[right]]
    return np.vstack([p, p[on_line]]), t


def test_duplicated_vertices_are_refused_naming_them():
    p, t = _cracked()
    with pytest.raises(ValueError, match=r"mesh: vertices 10 and 25 are duplicates \(both at "
                                         r"\(0.5, 0\); 5 such pair"):
        meshes.as_mesh((p, t))
    # the crack is real: without the check the halves share no vertex
    import skfem

    n_parts, _ = meshes.connected_parts(skfem.MeshTri(p.T, t.T))
    assert n_parts == 2


def test_a_last_vertex_in_no_element_is_refused():
    # scikit-fem counts vertices up to the largest index the elements use: a last unused
    # point once passed the check and divided by zero in simulate
    p, t = _grid()
    with pytest.raises(ValueError, match="vertex 25 belongs to no element"):
        meshes.as_mesh((np.vstack([p, [[3.0, 3.0]]]), t))
    import skfem

    with pytest.raises(ValueError, match="vertex 25 belongs to no element"):
        meshes.as_mesh(skfem.MeshTri(np.vstack([p, [[3.0, 3.0]]]).T, t.T))


def test_conflicting_dirichlet_values_at_a_shared_corner_are_refused():
    from continuum.field import HydraulicField

    m = meshes.rectangle(np.linspace(0, 1, 5), np.linspace(0, 1, 5))
    with pytest.raises(ValueError, match=r"boundary\['bottom'\]: the Dirichlet potential 1 at "
                                         r"node 0 \(x = \(0.0, 0.0\)\) conflicts with 0 of "
                                         r"part 'left'"):
        HydraulicField(m, boundary={"left": ("dirichlet", 0.0), "bottom": ("dirichlet", 1.0)})
    # equal values at the corner, or a position-dependent value that agrees there, are fine
    HydraulicField(m, boundary={"left": ("dirichlet", 0.0), "bottom": ("dirichlet", 0.0)})
    f = HydraulicField(m, boundary={"left": ("dirichlet", lambda x: x[:, 1]),
                                    "bottom": ("dirichlet", lambda x: x[:, 0])})
    assert f.steady_state().water_potential[0] == 0.0


def test_steady_state_uniqueness_is_checked_per_connected_piece():
    from continuum.field import HydraulicField

    p, t = _grid()
    two = meshes.with_parts(meshes.as_mesh((np.vstack([p, p + [5.0, 0.0]]),
                                            np.vstack([t, t + p.shape[0]]))),
                            left=lambda x: x[0] < 1e-9)
    assert meshes.connected_parts(two)[0] == 2
    f = HydraulicField(two, boundary={"left": ("dirichlet", 0.1)})
    with pytest.raises(ValueError, match=r"piece 1 \(25 nodes, e.g. node 25 at x = \(5.0, "
                                         r"0.0\)\) has no Dirichlet or Robin boundary"):
        f.steady_state()
    # a bulk exchange anchors the second piece: it relaxes to psi* = 0, the first to 0.1
    s = HydraulicField(two, boundary={"left": ("dirichlet", 0.1)}, k=1.0).steady_state()
    assert np.all(s.water_potential[25:] == pytest.approx(0.0, abs=1e-12))
    assert np.all((s.water_potential[:25] > 0) & (s.water_potential[:25] <= 0.1 + 1e-12))


def test_mesh_points_must_be_numbers():
    cells = np.array([[0, 1, 2]])
    with pytest.raises(ValueError, match="mesh points: expected numbers"):
        meshes.as_mesh(([["0", "0"], ["1", "0"], ["0", "1"]], cells))
    with pytest.raises(ValueError, match=r"mesh points: expected numbers, found a boolean"):
        meshes.as_mesh(([[0, 0], [1, 0], [0, True]], cells))
