"""Every example script runs in its quick mode and reproduces its stored key numbers.

Each script in ``examples/`` has ``main(argv) -> dict`` returning the figure's key numbers
(closed-form values, full-solution values, map values, errors); ``--quick`` reduces the
resolution so that one example takes a few seconds. The numbers are compared with
``tests/example_numbers.json``:

* a number is a result and must agree to ``RTOL`` (relative; the solvers run at tolerances of
  1e-8 to 1e-10, so a change beyond it is a change of the results, not noise);
* ``{"max": x}`` (keys ending in ``_error``: residuals, water-balance errors) is an upper bound,
  ten times the measured value, since these sit at the level of round-off or tolerance.

After a deliberate change of results, check the new numbers and store them again with
``python tests/test_examples.py --store [NAME ...]`` (runs those examples, default all, in
quick mode). A new example needs ``main(argv) -> dict`` and ``--quick``, an entry in
``FIGURES`` below, its stored numbers, and a page in ``docs/examples/``.
The full-resolution runs are the slow tests.
"""
import importlib.util
import json
import math
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
STORED = pathlib.Path(__file__).with_name("example_numbers.json")
RTOL = 1e-5
ATOL = 1e-12
# the figure each example writes (validity_competition writes several files)
FIGURES = {
    "fig2_competition": "fig2_competition.png",
    "fig3_tip_growth": "fig3_tip_growth.png",
    "fig5_steady_cylinder_maps": "fig5_steady_cylinder_maps.png",
    "fig6_apparent_modulus": "fig6_apparent_modulus.png",
    "fig7_dynamic_cylinder": "fig7_dynamic_cylinder.png",
    "fig8b_sphere": "fig8b_sphere.png",
    "validity_competition": "competition_convergence.png",
}


def load_example(name):
    """Import ``examples/<name>.py`` as a module (the folder is not a package)."""
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_example(name, out, quick=True):
    import matplotlib

    matplotlib.use("Agg")
    argv = ["--out", str(out)] + (["--quick"] if quick else [])
    numbers = load_example(name).main(argv)
    assert isinstance(numbers, dict) and numbers, f"{name}: main() returned no key numbers"
    figure = pathlib.Path(out) / FIGURES[name]
    assert figure.stat().st_size > 10_000, f"{name}: {figure} missing or empty"
    return numbers


def stored_numbers():
    return json.loads(STORED.read_text())


def test_every_example_is_tested():
    scripts = sorted(p.stem for p in EXAMPLES.glob("*.py"))
    assert scripts == sorted(FIGURES), ("every example needs an entry in FIGURES of "
                                        "tests/test_examples.py (see its docstring)")
    assert sorted(stored_numbers()) == sorted(FIGURES), (
        "store the quick-mode numbers: python tests/test_examples.py --store NAME")


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_example_quick_mode_reproduces_its_key_numbers(name, tmp_path):
    numbers = run_example(name, tmp_path)
    expected = stored_numbers()[name]
    assert sorted(numbers) == sorted(expected)
    for key, want in expected.items():
        got = numbers[key]
        assert math.isfinite(got), f"{name}: {key} = {got}"
        if isinstance(want, dict):
            assert got <= want["max"], f"{name}: {key} = {got:.3e} above {want['max']:.3e}"
        else:
            assert got == pytest.approx(want, rel=RTOL, abs=ATOL), f"{name}: {key}"


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(FIGURES))
def test_example_full_resolution_runs(name, tmp_path):
    numbers = run_example(name, tmp_path, quick=False)
    for key, value in numbers.items():
        assert math.isfinite(value), f"{name}: {key} = {value}"
    # errors at most the quick run's bound, or round-off accumulated over the longer run
    bounds = {k: max(v["max"], 1e-9) for k, v in stored_numbers()[name].items()
              if isinstance(v, dict)}
    for key, bound in bounds.items():
        assert numbers[key] <= bound, f"{name}: {key} = {numbers[key]:.3e}"


def store(out, names):
    """Run the examples ``names`` in quick mode and write their reference numbers."""
    table = stored_numbers() if STORED.exists() else {}
    table = {name: table[name] for name in table if name in FIGURES}
    for name in names:
        numbers = run_example(name, out)
        table[name] = {k: ({"max": float(f"{10 * max(v, 1e-15):.1e}")} if k.endswith("_error")
                           else v) for k, v in numbers.items()}
    STORED.write_text(json.dumps(table, indent=1, sort_keys=True) + "\n")
    print("wrote", STORED)


if __name__ == "__main__":
    import tempfile

    if sys.argv[1:2] != ["--store"] or not set(sys.argv[2:]) <= set(FIGURES):
        sys.exit(f"usage: python tests/test_examples.py --store [NAME ...], NAME in {sorted(FIGURES)}")
    sys.path.insert(0, str(ROOT))
    with tempfile.TemporaryDirectory() as tmp:
        store(tmp, sys.argv[2:] or sorted(FIGURES))
