"""One argument rule everywhere (issue 12, items 7 and 8): numbers are real numbers or numpy
scalars; booleans, strings and None are refused by name; integers are required where an
integer is meant (never truncated); every refusal comes before any work."""
import numpy as np
import pytest

import cellnet
from cellnet.numerics import validation
from continuum import Cylinder


@pytest.mark.parametrize("value, kind", [("1", "a string"), (True, "a boolean"),
                                         (np.bool_(False), "a boolean"), (None, "None"),
                                         (1 + 2j, "a complex number")])
def test_scalar_refuses_non_numbers_by_name(value, kind):
    with pytest.raises(ValueError, match=f"^E must be a real number, got {kind}"):
        validation.scalar("E", value)


@pytest.mark.parametrize("value", [2, 2.5, np.float32(2.5), np.int64(3), np.array(1.5)])
def test_scalar_accepts_numbers_and_numpy_scalars(value):
    assert validation.scalar("E", value) == float(value)


@pytest.mark.parametrize("value", [10.5, 10.0, "3", True, None])
def test_integer_refuses_non_integers(value):
    with pytest.raises(ValueError, match="^max_steps must be an integer"):
        validation.integer("max_steps", value, minimum=1)


def test_integer_accepts_numpy_integers_and_checks_bounds():
    assert validation.integer("n", np.int32(4), minimum=1) == 4
    with pytest.raises(ValueError, match="n must be an integer >= 1, got 0"):
        validation.integer("n", 0, minimum=1)


@pytest.mark.parametrize("value", ["1", True, ["1", "2", "3"], [1.0, True, 1.0],
                                   np.array([True, False, True])])
def test_per_cell_parameters_refuse_strings_and_booleans(value):
    with pytest.raises(ValueError, match="^E: expected a number"):
        cellnet.Tissue(cellnet.chain(3), E=value)


def test_per_cell_callable_returning_strings_is_refused():
    with pytest.raises(ValueError, match="^tau .*returned by the callable"):
        cellnet.Tissue(cellnet.chain(3), tau=lambda x: np.array(["1"] * 3))


@pytest.mark.parametrize("kwargs, name", [
    (dict(rtol="1e-6"), "rtol"), (dict(rtol=True), "rtol"), (dict(atol="1"), "atol"),
    (dict(max_steps=10.5), "max_steps"), (dict(max_steps="10"), "max_steps"),
    (dict(max_steps=True), "max_steps"), (dict(first_step="0.1"), "first_step"),
    (dict(fixed_step=True), "fixed_step"), (dict(checkpoint_steps=2.5), "checkpoint_steps"),
    (dict(check_conservation="no"), "check_conservation"), (dict(t_span=("0", 1)), "t_span"),
    (dict(t_eval=["0", "1"]), "t_eval"), (dict(on_checkpoint=3), "on_checkpoint")])
def test_simulate_refuses_by_name_before_any_work(kwargs, name):
    tissue = cellnet.Tissue(cellnet.chain(3))
    t_span = kwargs.pop("t_span", (0.0, 1.0))
    with pytest.raises(ValueError, match=f"^{name}"):
        tissue.simulate(t_span, **kwargs)


def test_tissue_flags_and_modes_are_checked():
    with pytest.raises(ValueError, match="^division must be True or False"):
        cellnet.Tissue(cellnet.chain(3), division="yes")
    with pytest.raises(ValueError, match="^growth"):
        cellnet.Tissue(cellnet.chain(3), growth=["linear"])


def test_chain_refuses_string_lengths():
    with pytest.raises(ValueError, match="^cell_length"):
        cellnet.chain(3, cell_length="1")
    with pytest.raises(ValueError, match="^cell_length"):
        cellnet.chain(3, cell_length=[1.0, True, 1.0])
    with pytest.raises(ValueError, match="^spacing"):
        cellnet.square_lattice(2, 2, spacing="1")


@pytest.mark.parametrize("kwargs, match", [
    (dict(max_iterations=0), "max_iterations must be an integer >= 1, got 0"),
    (dict(max_iterations=2.5), "max_iterations must be an integer"),
    (dict(tol=-1.0), "tol must be > 0, got -1.0"), (dict(tol=0.0), "tol must be > 0"),
    (dict(tol="1e-9"), "tol must be a real number")])
def test_steady_state_arguments(kwargs, match):
    tissue = cellnet.Tissue(cellnet.chain(3), k=1.0)
    with pytest.raises(ValueError, match=match):
        tissue.steady_state(**kwargs)


def test_steady_state_one_iteration_is_allowed():
    # one Newton step is exact for the linear problem (outer exchange, fixed pi, linear law)
    tissue = cellnet.Tissue(cellnet.chain(3), kappa_outer=1.0, psi_outer=0.1, pi=0.2)
    state = tissue.steady_state(max_iterations=1, tol=1.0)
    assert state.newton_iterations == 1


@pytest.mark.parametrize("args", [("1", 0.5), (1.0, "0.5"), (True, 0.5), (1.0, None)])
def test_cylinder_refuses_non_numbers(args):
    with pytest.raises(ValueError, match="^(A|dtau) must be a real number"):
        Cylinder(*args)


@pytest.mark.parametrize("kwargs, match", [
    (dict(n_points=0), "n_points must be an integer >= 2, got 0"),
    (dict(n_points=10.5), "n_points must be an integer"),
    (dict(N=16.5), "N must be an integer"), (dict(max_N=True), "max_N must be an integer"),
    (dict(guess=3.0), "guess: expected a SteadyCylinder")])
def test_cylinder_steady_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Cylinder(1.0, 0.5).steady(**kwargs)


def test_cylinder_simulate_refuses_large_N_with_the_reason():
    # the former nested path refuses at once with the reason (a large N would run past 60 s
    # with scipy's numerical Jacobian); the default DAE path takes any N
    with pytest.raises(ValueError, match=r"N must be <= 19 with method='nested'.*nested Newton"):
        Cylinder(1.0, 0.5).simulate((0.0, 1.0), N=100, method="nested")


@pytest.mark.parametrize("kwargs, match", [
    (dict(N=12.0), "N must be an integer"), (dict(N=3), "N must be an integer >= 4"),
    (dict(rtol="1e-6"), "rtol must be a real number"), (dict(rtol=2.0), "rtol: must lie"),
    (dict(atol=0.0), "atol must be > 0"), (dict(method="RK45"), "method must be one of")])
def test_cylinder_simulate_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Cylinder(1.0, 0.5).simulate((0.0, 1.0), **kwargs)


# -- the same rule in the other models (found by tools/campaign.py) -------------------------

def test_restart_from_a_missing_or_foreign_file_says_what_it_is(tmp_path):
    tissue = cellnet.Tissue(cellnet.chain(3))
    with pytest.raises(ValueError, match="^restart: no such checkpoint file"):
        tissue.simulate((0.0, 1.0), restart=str(tmp_path / "none.h5"))
    garbage = tmp_path / "garbage.h5"
    garbage.write_bytes(b"not hdf5 at all" * 100)
    with pytest.raises(ValueError, match="^restart: .* is not a cellnet checkpoint"):
        tissue.simulate((0.0, 1.0), restart=str(garbage))
    import h5py

    plain = tmp_path / "plain.h5"
    with h5py.File(plain, "w") as f:
        f["volume"] = np.ones(3)
    with pytest.raises(ValueError, match="^restart: .* is not a cellnet checkpoint"):
        tissue.simulate((0.0, 1.0), restart=str(plain))


@pytest.mark.parametrize("kwargs, match", [
    (dict(rtol="1e-6"), "^rtol must be a real number"), (dict(max_steps=10.5), "^max_steps"),
    (dict(first_step=True), "^first_step"), (dict(fixed_step="0.1"), "^fixed_step")])
def test_rod_step_controls(kwargs, match):
    from continuum import Rod

    with pytest.raises(ValueError, match=match):
        Rod(n_cells=10).simulate((0.0, 1.0), **kwargs)


@pytest.mark.parametrize("kwargs, match", [
    (dict(rtol="1e-6"), "^rtol must be a real number"), (dict(max_steps=10.5), "^max_steps")])
def test_vertex_and_field_step_controls(kwargs, match):
    from cellnet.vertex import VertexTissue
    from continuum.field import HydraulicField
    from continuum.meshes import rectangle

    with pytest.raises(ValueError, match=match):
        VertexTissue(cellnet.hex_lattice(3, 3)).simulate((0.0, 0.1), **kwargs)
    field = HydraulicField(rectangle(np.linspace(0, 1, 4), np.linspace(0, 1, 4)), k=1.0)
    with pytest.raises(ValueError, match=match):
        field.simulate((0.0, 0.1), **kwargs)


def test_anisotropy_of_a_vector_is_refused_by_name():
    from homogenisation import anisotropy

    with pytest.raises(ValueError, match="^K: a permeability tensor must be a square"):
        anisotropy([1.0, 2.0])


def test_sphere_thin_shell_says_why_instead_of_a_type_error():
    from continuum import Sphere

    with pytest.raises(RuntimeError, match="^Sphere.elastic_steady: the quasi-steady"):
        Sphere(1.0, 1.001).elastic_steady()
