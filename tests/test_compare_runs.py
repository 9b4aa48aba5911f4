"""tools/compare_runs.py: bit-for-bit comparison of two run files, attributes ignored."""
import importlib.util
import pathlib

import h5py
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("compare_runs", ROOT / "tools" / "compare_runs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _write(path, attrs, **data):
    with h5py.File(path, "w") as f:
        f.attrs.update(attrs)
        for name, value in data.items():
            f[name] = value


def test_compare_runs_sees_every_changed_bit_and_no_attribute(tmp_path, capsys):
    tool = _tool()
    x = np.linspace(0.0, 1.0, 5)
    _write(tmp_path / "a.h5", {"cellnet_version": "1"}, t=x, **{"g/p": np.array([np.nan, 1.0])})
    _write(tmp_path / "b.h5", {"cellnet_version": "2", "stats": "{}"}, t=x.copy(),
           **{"g/p": np.array([np.nan, 1.0])})
    assert tool.compare_files(tmp_path / "a.h5", tmp_path / "b.h5") == []
    y = x.copy()
    y[2] = np.nextafter(y[2], 1.0)  # one unit in the last place
    _write(tmp_path / "c.h5", {}, t=y, extra=np.zeros(2), **{"g/p": np.array([1.0, 1.0])})
    lines = tool.compare_files(tmp_path / "a.h5", tmp_path / "c.h5")
    assert any(line.startswith("  t: values differ") for line in lines)
    assert any("g/p: values differ" in line and "NaN in one only" in line for line in lines)
    assert any(line.startswith("  extra: only in") for line in lines)
    assert not any("extra" in line for line in tool.compare_files(
        tmp_path / "a.h5", tmp_path / "c.h5", allow_extra=True))
    (tmp_path / "x").mkdir()
    (tmp_path / "y").mkdir()
    (tmp_path / "x" / "a.h5").write_bytes((tmp_path / "a.h5").read_bytes())
    (tmp_path / "y" / "a.h5").write_bytes((tmp_path / "b.h5").read_bytes())
    assert tool.main([str(tmp_path / "x"), str(tmp_path / "y")]) == 0
    assert "a.h5: identical (2 datasets)" in capsys.readouterr().out
    (tmp_path / "y" / "a.h5").write_bytes((tmp_path / "c.h5").read_bytes())
    assert tool.main([str(tmp_path / "x"), str(tmp_path / "y")]) == 1
