"""Every registered model adapter offers what the application layer calls, and adapters
import their model only when used."""
import subprocess
import sys

import pytest

from cellnet.app import registry


@pytest.mark.parametrize("model", registry.MODELS)
def test_each_adapter_has_the_parts_the_layer_calls(model):
    ad = registry.adapter(model)
    assert isinstance(ad, registry.Adapter) and registry.adapter(model) is ad  # looked up once
    assert isinstance(ad.SCHEMA, dict) and ad.SCHEMA
    for table, keys in ad.SCHEMA.items():
        for key, (check, _default) in keys.items():
            assert callable(check), f"{model}: {table}.{key}"
    for name in ("compute", "plot", "simulated_time", "build", "cross_check", "check_sweep",
                 "summary_lines", "plot_run"):
        assert callable(getattr(ad, name)), f"{model}: {name}"
    assert callable(ad.own_save) or callable(ad.datasets)
    if not ad.no_sweep:
        assert callable(ad.final_profiles), f"{model}: final_profiles (sweeps)"
    for hook in ("vtk_frames", "vtk_extra", "cell_fields", "build_network"):
        assert getattr(ad, hook) is None or callable(getattr(ad, hook)), f"{model}: {hook}"


def test_an_adapter_without_its_required_parts_is_refused():
    import types

    module = types.ModuleType("cellnet.app.models.broken")
    module.SCHEMA = {"x": {}}
    module.compute = module.plot = lambda *a: None
    with pytest.raises(TypeError, match="lacks simulated_time, save or datasets"):
        registry.Adapter("broken", module)


def test_the_optional_hooks_take_their_defaults():
    import types

    from cellnet.app.outcome import Outcome

    module = types.ModuleType("cellnet.app.models.bare")
    module.SCHEMA = {"x": {}}
    module.compute = module.plot = module.simulated_time = module.datasets = lambda *a: None
    ad = registry.Adapter("bare", module)
    assert ad.build({}) is None and ad.cross_check({}, {}) is None
    assert ad.defaults == {} and ad.optional_tables == () and ad.no_sweep is None
    assert not ad.checkpoints and not ad.units and ad.vtk_frames is None
    assert ad.plot_run("x.png", {}, None) is None
    assert ad.summary_lines({}, Outcome("bare", True, "ok", {"a": 1.0})) == [
        "a                1"]
    assert registry.models_with("vtk_frames") == ["network", "vertex", "field",
                                                  "morphoelastic"]


def test_importing_every_adapter_loads_no_model():
    code = ("import sys; from cellnet.app import registry\n"
            "for m in registry.MODELS: registry.adapter(m)\n"
            "import cellnet.app.scene, cellnet.app.cli\n"
            "loaded = [m for m in ('continuum', 'homogenisation', 'cellnet.tissue', "
            "'cellnet.numerics._kernels', 'scipy', 'dask') if m in sys.modules]\n"
            "print(' '.join(loaded))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.split() == []
