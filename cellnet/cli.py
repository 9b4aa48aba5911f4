"""The ``cellnet`` command.

``cellnet run [SCENE] [-o FILE] [--checkpoint-every N] [--restart CKPT] [-q]``
    Run a scene (a built-in name or a TOML file; default: the built-in ``default`` chain),
    print a summary, write the HDF5 file and a PNG figure next to it.
    ``--checkpoint-every N`` writes ``FILE.ckpt.h5`` every ``N`` accepted steps (chain and
    network models; atomically replaced, with the scene in ``FILE.ckpt.json``);
    ``--restart FILE.ckpt.h5`` continues such a run bit for bit (the scene is read from the
    ``.json`` beside the checkpoint unless given). The checkpoint is removed once the result
    file is written. ``cellnet run --list`` lists the built-in scenes.
``cellnet sweep SCENE [-o FILE] [--address ADDR] [--workers N]``
    Run the parameter grid of the scene's ``[sweep]`` table on Dask (a local cluster by
    default) and gather the points into one HDF5 file; failed points are recorded.
``cellnet compare [STUDY] [-o DIR] [--quick]``
    A discrete-vs-continuum validity study (``homogenisation.compare``): tables and figures
    of error norms against ``l/L_h`` with fitted orders, decay rates and transition lengths.
``cellnet plot FILE [-o PNG]``
    Standard figures of a stored run: profiles at six times and the space-time map of the
    pressure (chains, rods), the pressure on the cells (2D tissues), the stress profiles and
    maps (cylinder; profiles over time and the elongation rate for a dynamic one), the
    steady competition and tip-growth profiles (self-similar, tip), the turgor profiles and
    radii of the hollow sphere (sphere), the convergence table (comparison).
``cellnet info``
    Versions, numba threading layer and cache location.
``cellnet bench [ARGS...]``
    The benchmarks of ``cellnet.bench`` (when that module is installed).

A progress line over simulated time goes to stderr during chain, network, rod, sphere and
dynamic cylinder runs when stderr is a terminal (``--progress`` forces it, ``-q`` silences
everything but errors; steady solutions and studies have none). Chain and network runs drive
it by the integrator's checkpoint callback, the continuum models by the ``progress`` argument
of their ``simulate`` methods; the result is the same with and without it.

Exit codes: 0 success, 2 bad scene or arguments (nothing written), 3 numerical failure (the
partial result is still written), 1 anything else.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

EXIT_OK, EXIT_ERROR, EXIT_BAD_INPUT, EXIT_NUMERICAL = 0, 1, 2, 3
PROGRESS_STEPS = 200  # accepted steps between progress updates when not checkpointing


class ProgressLine:
    """A one-line progress bar over simulated time on ``stream`` (stderr).

    Parameters
    ----------
    t_end : float
        The end of the simulated time span (the model's time unit).
    stream : file, optional
        Default ``sys.stderr``.
    width : int
        Characters of the bar.

    Calling it with a simulated time ``t`` redraws the line (at most once per percent);
    :meth:`close` ends the line.
    """

    def __init__(self, t_end, stream=None, width=30):
        self.t_end, self.stream, self.width = float(t_end), stream or sys.stderr, width
        self.shown, self.percent = False, -1

    def __call__(self, t):
        frac = min(max(t / self.t_end, 0.0), 1.0) if self.t_end > 0 else 1.0
        k = int(round(frac * self.width))
        percent = int(100 * frac)
        if self.shown and percent == self.percent and frac < 1.0:
            return  # redraw once per percent: some models report every solver step
        self.percent = percent
        self.stream.write(f"\r[{'#' * k}{'.' * (self.width - k)}] t = {t:.4g} / "
                          f"{self.t_end:.4g} ({100 * frac:3.0f}%)")
        self.stream.flush()
        self.shown = True

    def close(self):
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


def _plot_chain(path_png, scene, tissue, result, summary):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    idx = np.unique(np.linspace(0, len(result.t) - 1, 6).astype(int))
    for i in idx:
        V = np.asarray(result.volume[i])
        x = (np.cumsum(V) - 0.5 * V) / (summary["L_h"] if summary["L_h"] else 1.0)
        ax1.plot(x, result.pressure[i], label=f"t = {result.t[i]:.3g}")
        strain = np.asarray(result.volume[i]) / np.asarray(result.grown_volume[i]) - 1.0
        growth = np.maximum(strain - tissue.eps_star, 0.0) / tissue.tau
        ax2.plot(x, growth, label=f"t = {result.t[i]:.3g}")
    ax1.set_xlabel("position / L_h")
    ax1.set_ylabel("turgor pressure p")
    ax1.set_title(f"{scene['name']}: {summary['cells_per_L_h']:.3g} cells per L_h")
    ax2.set_xlabel("position / L_h")
    ax2.set_ylabel("growth rate (eps - eps*)_+ / tau")
    ax1.legend(fontsize=8)
    fig.savefig(path_png, dpi=120)
    plt.close(fig)


def _sidecar(checkpoint):
    base = checkpoint[:-3] if checkpoint.endswith(".h5") else checkpoint
    return base + ".json"


def _write_json_atomic(path, data):
    import tempfile

    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".json", dir=folder)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(data, fh)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def cmd_run(args) -> int:
    from . import scene as scenes

    if args.list:
        for name, sc in scenes.BUILTIN_SCENES.items():
            model = sc.get("model", "chain")
            print(f"{name:22s} {model:13s} {sc['description']}")
        return EXIT_OK
    restart = args.restart
    try:
        if args.checkpoint_every is not None and args.checkpoint_every < 1:
            raise scenes.SceneError("--checkpoint-every", f"expected an integer >= 1, got "
                                                          f"{args.checkpoint_every}")
        side = None
        if restart is not None:
            if not os.path.exists(restart):
                raise scenes.SceneError("--restart", f"no checkpoint {restart!r}")
            if os.path.exists(_sidecar(restart)):
                with open(_sidecar(restart)) as fh:
                    side = json.load(fh)
        if args.scene is None and side is not None:
            scene = scenes.validate_scene(side["scene"])
        else:
            scene = scenes.load_scene(args.scene or "default")
        prepared = scenes.prepare(scene)
    except (ValueError, OSError) as exc:
        print(f"cellnet run: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.output or (side["output"] if side else None) or f"{scene['name']}.h5"
    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder):
        print(f"cellnet run: output folder {folder} does not exist", file=sys.stderr)
        return EXIT_BAD_INPUT
    tissue_model = scene["model"] in ("chain", "network")
    if (args.checkpoint_every or restart) and not tissue_model:
        print(f"cellnet run: checkpoints are available for chain and network models, not "
              f"{scene['model']!r}", file=sys.stderr)
        return EXIT_BAD_INPUT
    every = args.checkpoint_every or (side or {}).get("checkpoint_steps")
    checkpoint = None
    if every:
        checkpoint = restart or os.path.splitext(out)[0] + ".ckpt.h5"
        _write_json_atomic(_sidecar(checkpoint), {"scene": scene, "output": os.path.abspath(
            out), "checkpoint_steps": int(every)})
    t_end = scenes.simulated_time(scene)
    show = not args.quiet and (args.progress or sys.stderr.isatty()) and t_end is not None
    progress = ProgressLine(t_end) if show else None
    progress_file = None
    if progress is not None and checkpoint is None and tissue_model:  # a private checkpoint
        progress_file = os.path.join(folder, f".{os.path.basename(out)}.progress.h5")
    study_dir = os.path.splitext(out)[0] + "_study"
    try:
        outcome = scenes.compute(scene, prepared=prepared,
                                 checkpoint=checkpoint or progress_file,
                                 checkpoint_steps=int(every or PROGRESS_STEPS),
                                 restart=restart, progress=progress, out_dir=study_dir)
    except scenes.SceneError as exc:
        print(f"cellnet run: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    finally:
        if progress is not None:
            progress.close()
        if progress_file and os.path.exists(progress_file):
            os.remove(progress_file)
    if not outcome.ok:
        print(f"cellnet run: {outcome.message}", file=sys.stderr)
    scenes.save_outcome(out, scene, outcome)
    if outcome.ok and checkpoint is not None:  # the result is complete: the checkpoint is spent
        for path in (checkpoint, _sidecar(checkpoint)):
            if os.path.exists(path):
                os.remove(path)
    png = os.path.splitext(out)[0] + ".png"
    plotted = False
    if not args.no_plot:
        if scene["model"] == "chain" and "cells_per_L_h" in outcome.summary:
            _plot_chain(png, scene, outcome.tissue, outcome.result, outcome.summary)
            plotted = True
        else:
            plotted = plot_file(out, png)
    if not args.quiet:
        print(f"scene            {scene['name']}: {scene['description']}")
        for line in scenes.summary_lines(scene, outcome):
            print(line)
        print(f"wrote            {out}" + (f", {png}" if plotted else ""))
    if args.json:
        print(json.dumps(outcome.summary))
    return EXIT_OK if outcome.ok else EXIT_NUMERICAL


def cmd_sweep(args) -> int:
    from . import scene as scenes

    try:
        scene = scenes.load_scene(args.scene)
        if not scene.get("sweep"):
            raise scenes.SceneError("sweep", "the scene has no [sweep] table")
        n_points = len(scenes.expand_sweep(scene))
    except (ValueError, OSError) as exc:
        print(f"cellnet sweep: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        from .sweep import run_sweep
    except ImportError as exc:
        print(f"cellnet sweep: needs dask.distributed ({exc}); pip install 'cellnet[sweep]'",
              file=sys.stderr)
        return EXIT_ERROR
    out = args.output or f"{scene['name']}_sweep.h5"

    def progress(done, total):
        if not args.quiet:
            print(f"\r{done}/{total} points", end="", file=sys.stderr, flush=True)

    results = run_sweep(scene, out, address=args.address, n_workers=args.workers,
                        progress=progress)
    failed = [i for i, r in enumerate(results) if not r["ok"]]
    if not args.quiet:
        print(f"\n{n_points} points, {len(failed)} failed; wrote {out}")
        for i in failed:
            print(f"  point {i}: {results[i]['error']}")
    return EXIT_OK if not failed else EXIT_NUMERICAL


def cmd_compare(args) -> int:
    from homogenisation.compare import SCENES, run_validity_study  # lazy: optional layer

    if args.study not in SCENES:
        print(f"cellnet compare: unknown study {args.study!r} (available: "
              f"{', '.join(SCENES)})", file=sys.stderr)
        return EXIT_BAD_INPUT
    report = run_validity_study(args.study, out_dir=args.output, quick=args.quick)
    if not args.quiet:
        variable = "l/a (cell size over disc radius)" if args.study == "disc" else "l/L_h"
        for row in report["orders"]:
            shown = ", ".join(f"{k[len('order_'):]} {v:.2f}" for k, v in row.items()
                              if k.startswith("order_") and not k.startswith("order_all"))
            label = "".join(f"{key} = {row[key]}: " for key in ("eta", "rim")
                            if row.get(key) is not None)
            print(f"{label}fitted orders in {variable}: {shown}")
        print("wrote " + ", ".join(str(f) for f in report["files"]))
    return EXIT_OK


def plot_file(path, png) -> bool:
    """Draw the standard figure of a stored run into ``png``; False if nothing to draw."""
    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    with h5py.File(path, "r") as f:
        model = f.attrs.get("model", "network")
        if isinstance(model, bytes):
            model = model.decode()
        data = {}
        f.visititems(lambda name, obj: data.__setitem__(name, obj[...])
                     if isinstance(obj, h5py.Dataset) else None)
    if model == "comparison":
        xname = "h" if "table/h" in data else "l_over_a"  # disc study: l over the radius
        if f"table/{xname}" not in data:
            return False
        fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
        h = data[f"table/{xname}"]
        for name, values in data.items():
            if name.startswith("table/") and "err" in name and values.dtype.kind == "f":
                ok = np.isfinite(values) & (values > 0)
                if ok.any():
                    ax.loglog(h[ok], values[ok], "o-", label=name[len("table/"):])
        ax.set(xlabel="l / L_h" if xname == "h" else "l / a", ylabel="error",
               title="discrete vs continuum")
        ax.legend(fontsize=7)
    elif model == "self-similar":
        if "k" not in data:
            return False
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
        for i, k in enumerate(data["k"]):
            s = data[f"k{i}/s"]
            line, = ax1.plot(s, data[f"k{i}/p"], label=f"k = {k:g}")
            ax1.plot(s, data[f"k{i}/p_asymptotic"], "--", color=line.get_color())
            ax2.plot(s, data[f"k{i}/dv"], color=line.get_color())
        for ax in (ax1, ax2):
            ax.set_xlim(-6.0, 6.0)
            ax.set_xlabel("s (L_h)")
        ax1.set(ylabel="p (E0)", title="steady competition: full (solid), first order "
                                       "(dashed)")
        ax2.set(ylabel="v' (1/tau)", title="expansion rate")
        ax1.legend(fontsize=8)
    elif model == "tip":
        if "k" not in data:
            return False
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
        for i, k in enumerate(data["k"]):
            line, = ax1.plot(data[f"k{i}/full/s"], data[f"k{i}/full/p"], label=f"k = {k:g}")
            ax1.plot(data[f"k{i}/asymptotic/s"], data[f"k{i}/asymptotic/p"], "--",
                     color=line.get_color())
            ax2.plot(data[f"k{i}/full/s"], data[f"k{i}/full/eps"], color=line.get_color())
            ax2.plot(data[f"k{i}/asymptotic/s"], data[f"k{i}/asymptotic/eps"], "--",
                     color=line.get_color())
            ax2.axvline(data["Sigma_full"][i], color=line.get_color(), lw=0.6, ls=":")
        s_end = max(data[f"k{i}/asymptotic/s"][-1] for i in range(data["k"].size))
        for ax in (ax1, ax2):
            ax.set_xlim(0.0, s_end)
            ax.set_xlabel("s from the apex (L_h)")
        ax1.set(ylabel="p (E0)", title="tip growth: full (solid), first order (dashed)")
        ax2.set(ylabel="eps", title="strain (dotted: Sigma, full)")
        ax1.legend(fontsize=8)
    elif model == "sphere":
        if "t" not in data or data["t"].size == 0 or "p" not in data:
            return False
        t = data["t"]
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
        x = data["r"] if "r" in data else np.broadcast_to(data["R"], data["p"].shape)
        for i in np.unique(np.linspace(0, t.size - 1, 6).astype(int)):
            ax1.plot(x[i], data["p"][i], "o-", ms=2, label=f"t = {t[i]:.3g}")
        ax1.set(xlabel="r (L_h)" if "r" in data else "R (L_h)", ylabel="turgor p (mu)",
                title="hollow sphere")
        ax1.legend(fontsize=8)
        ax2.plot(t, data["outer_radius"], label="outer radius b")
        ax2.plot(t, data["inner_radius"], label="inner radius a")
        ax2.set(xlabel="time (tau)", ylabel="radius (L_h)")
        ax2.legend(fontsize=8)
    elif model == "cylinder" and "t" in data:  # the dynamic stem
        t = data["t"]
        if t.size == 0 or "p" not in data:
            return False
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
        x = data["r"] if "r" in data else np.broadcast_to(data["R"], data["p"].shape)
        for i in np.unique(np.linspace(0, t.size - 1, 6).astype(int)):
            line, = ax1.plot(x[i], data["p"][i], label=f"t = {t[i]:.3g}")
            if "T_z" in data:
                ax1.plot(x[i], data["T_z"][i], "--", color=line.get_color())
        ax1.set(xlabel="r (L_h)" if "r" in data else "R (L_h)",
                ylabel="p (solid), T_z (dashed) (mu)", title="growing stem")
        ax1.legend(fontsize=8)
        ax2.plot(t, data["zeta_dot"])
        ax2.set(xlabel="time (tau0)", ylabel="zeta_dot (1/tau0)",
                title="relative elongation rate")
    elif model == "cylinder":
        n_panels = 3 if "map/zeta_dot" in data else 1
        fig, axes = plt.subplots(1, n_panels, figsize=(5.5 * n_panels, 4.2),
                                 constrained_layout=True, squeeze=False)
        ax = axes[0, 0]
        R = data.get("R")
        for name in ("p", "t_r", "t_theta", "t_z", "T_z"):
            if name in data and R is not None:
                ax.plot(R, data[name], label=name)
        ax.set(xlabel="R (L_h)", ylabel="stress, pressure (mu)", title="steady stem")
        ax.legend(fontsize=8)
        if n_panels == 3:
            A, dtau = data["map/A_values"], data["map/dtau_values"]
            for ax, name, title in ((axes[0, 1], "delta_T_z", "T_z(A) - T_z(0)"),
                                    (axes[0, 2], "M_z_ratio", "M_z / M_z^0")):
                mesh = ax.pcolormesh(A, dtau, data[f"map/{name}"], shading="auto")
                ax.set(xlabel="A (L_h)", ylabel="dtau", title=title)
                fig.colorbar(mesh, ax=ax)
    elif model == "rod":
        if "t" not in data or data["t"].size == 0:
            return False
        t = data["t"]
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
        y = data.get("p", data.get("eps", data.get("v")))
        yname = "p" if "p" in data else ("eps" if "eps" in data else "v")
        if y is None:
            return False
        x = data["s"] if "s" in data else np.broadcast_to(data["S0"], y.shape)
        for i in np.unique(np.linspace(0, t.size - 1, 6).astype(int)):
            ax1.plot(x[i], y[i], label=f"t = {t[i]:.3g}")
        ax1.set(xlabel="s (L_h)" if "s" in data else "S0 (L_h)", ylabel=yname)
        ax1.legend(fontsize=8)
        mesh = ax2.pcolormesh(data["S0"], t, y, shading="auto")
        ax2.set(xlabel="S0 (L_h)", ylabel="time (tau)", title=yname)
        fig.colorbar(mesh, ax=ax2)
    else:
        if "t" not in data or data["t"].size == 0:
            return False
        t = data["t"]
        name = next((n for n in ("pressure", "water_potential", "volume", "grown_volume",
                                 "osmotic_pressure") if n in data), None)
        if name is None:
            return False
        p = data[name]
        pos = data.get("network/position")
        dim = pos.shape[1] if pos is not None else 1
        if dim == 1:
            fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
            if "volume" in data:
                V = data["volume"]
                x = np.nancumsum(V, axis=1) - 0.5 * V  # current cell centres
                xlabel = "position"
            else:
                x = np.broadcast_to(np.arange(p.shape[1]), p.shape)
                xlabel = "cell index"
            for i in np.unique(np.linspace(0, t.size - 1, 6).astype(int)):
                ax1.plot(x[i], p[i], label=f"t = {t[i]:.3g}")
            ax1.set(xlabel=xlabel, ylabel=name)
            ax1.legend(fontsize=8)
            mesh = ax2.pcolormesh(np.arange(p.shape[1]), t, p, shading="auto")
            ax2.set(xlabel="cell index", ylabel="time", title=name)
            fig.colorbar(mesh, ax=ax2)
        else:
            fig, ax = plt.subplots(figsize=(6, 5), constrained_layout=True)
            last = p[-1][: pos.shape[0]]
            sc = ax.scatter(pos[:, 0], pos[:, 1], c=last, s=20)
            ax.set(aspect="equal", title=f"{name} at t = {t[-1]:.3g}")
            fig.colorbar(sc, ax=ax)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return True


def cmd_plot(args) -> int:
    import h5py

    try:
        h5py.File(args.file, "r").close()
    except OSError as exc:
        print(f"cellnet plot: cannot read {args.file}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.output or os.path.splitext(args.file)[0] + "_plot.png"
    if not plot_file(args.file, out):
        print(f"cellnet plot: nothing to draw in {args.file}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not args.quiet:
        print(f"wrote {out}")
    return EXIT_OK


def cmd_info(args) -> int:
    import h5py
    import numba
    import numpy
    import scipy

    from . import __version__

    print(f"cellnet {__version__}")
    print(f"python {sys.version.split()[0]}, numpy {numpy.__version__}, "
          f"scipy {scipy.__version__}, numba {numba.__version__}, h5py {h5py.__version__}")
    try:
        import dask
        import distributed

        print(f"dask {dask.__version__}, distributed {distributed.__version__}")
    except ImportError:
        print("dask.distributed not installed (cellnet sweep unavailable)")
    try:
        from numba.np.ufunc import parallel

        layer = parallel._get_threading_layer() if hasattr(parallel, "_get_threading_layer") \
            else numba.config.THREADING_LAYER
    except Exception:  # the layer is only known once a parallel kernel has run
        layer = numba.config.THREADING_LAYER
    print(f"numba threading layer {layer}, threads {numba.config.NUMBA_NUM_THREADS}")
    cache = numba.config.CACHE_DIR or os.path.join(os.path.dirname(__file__), "__pycache__")
    print(f"numba cache {cache}")
    return EXIT_OK


def cmd_bench(args) -> int:
    import importlib
    import importlib.util

    if importlib.util.find_spec("cellnet.bench") is None:
        print("cellnet bench: the benchmark module cellnet/bench.py is not installed in this "
              "checkout", file=sys.stderr)
        return EXIT_ERROR
    bench = importlib.import_module("cellnet.bench")
    rc = bench.main(list(args.args))
    return int(rc or 0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="cellnet", description=__doc__.splitlines()[0],
                                     epilog="exit codes: 0 ok, 2 bad input, 3 numerical "
                                            "failure (partial output written), 1 other")
    sub = parser.add_subparsers(dest="command")
    run = sub.add_parser("run", help="run a scene (default: the built-in default scene)")
    run.add_argument("scene", nargs="?", default=None,
                     help="built-in scene name or TOML file (default: default)")
    run.add_argument("-o", "--output", help="HDF5 output file (default: SCENE.h5)")
    run.add_argument("--list", action="store_true", help="list the built-in scenes")
    run.add_argument("--no-plot", action="store_true", help="do not write the PNG figure")
    run.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    run.add_argument("--json", action="store_true", help="print the summary as JSON")
    run.add_argument("--checkpoint-every", type=int, metavar="N",
                     help="write FILE.ckpt.h5 every N accepted steps")
    run.add_argument("--restart", metavar="CKPT", help="continue from a checkpoint")
    run.add_argument("--progress", action="store_true",
                     help="show the progress line even when stderr is not a terminal")
    sweep = sub.add_parser("sweep", help="run a scene's parameter grid on Dask")
    sweep.add_argument("scene", help="built-in scene name or TOML file with a [sweep] table")
    sweep.add_argument("-o", "--output", help="HDF5 output (default: NAME_sweep.h5)")
    sweep.add_argument("--address", help="scheduler address of an existing Dask cluster")
    sweep.add_argument("--workers", type=int, default=2, help="local cluster workers")
    sweep.add_argument("-q", "--quiet", action="store_true")
    compare = sub.add_parser("compare", help="discrete-vs-continuum validity study")
    compare.add_argument("study", nargs="?", default="competition",
                         help="validity study (default: %(default)s)")
    compare.add_argument("-o", "--output", default=".", help="output folder")
    compare.add_argument("--quick", action="store_true", help="fewer resolutions")
    compare.add_argument("-q", "--quiet", action="store_true")
    plot = sub.add_parser("plot", help="standard figures of a stored run")
    plot.add_argument("file", help="HDF5 file written by cellnet run")
    plot.add_argument("-o", "--output", help="PNG file (default: FILE_plot.png)")
    plot.add_argument("-q", "--quiet", action="store_true")
    sub.add_parser("info", help="versions, threading layer, numba cache location")
    bench = sub.add_parser("bench", help="benchmarks (cellnet.bench), arguments passed on")
    bench.add_argument("args", nargs=argparse.REMAINDER)
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["bench"]:
        # everything after "bench" is the benchmark's own (argparse's REMAINDER would refuse
        # a first argument that looks like an option, e.g. ``cellnet bench --n 1000``)
        try:
            return cmd_bench(argparse.Namespace(command="bench", args=argv[1:]))
        except SystemExit as exc:  # the benchmark's argparse: --help (0) or bad arguments (2)
            return int(exc.code or 0)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or bad arguments (2)
        return int(exc.code or 0)
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    handler = {"run": cmd_run, "sweep": cmd_sweep, "compare": cmd_compare,
               "plot": cmd_plot, "info": cmd_info, "bench": cmd_bench}[args.command]
    try:
        return handler(args)
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # noqa: BLE001 - the documented catch-all exit code
        print(f"cellnet {args.command}: unexpected error: {type(exc).__name__}: {exc}",
              file=sys.stderr)
        if os.environ.get("CELLNET_DEBUG"):
            raise
        return EXIT_ERROR


if __name__ == "__main__":
    sys.exit(main())
