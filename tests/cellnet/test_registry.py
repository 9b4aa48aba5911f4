"""Every registered model adapter offers what the application layer calls, and adapters
import their model only when used."""
import subprocess
import sys

import pytest

from cellnet.app import registry


@pytest.mark.parametrize("model", registry.MODELS)
def test_each_adapter_has_the_parts_the_layer_calls(model):
    ad = registry.adapter(model)
    assert isinstance(ad.SCHEMA, dict) and ad.SCHEMA
    for table, keys in ad.SCHEMA.items():
        for key, (check, _default) in keys.items():
            assert callable(check), f"{model}: {table}.{key}"
    for name in ("compute", "plot", "simulated_time"):
        assert callable(getattr(ad, name)), f"{model}: {name}"
    assert callable(getattr(ad, "save", None)) or callable(getattr(ad, "datasets", None))
    if not getattr(ad, "NO_SWEEP", None):
        assert callable(ad.final_profiles), f"{model}: final_profiles (sweeps)"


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
