"""The ``cellnet`` command.

``cellnet run [SCENE] [-o FILE]``
    Run a scene (default: the built-in ``default`` chain), print a summary, write the HDF5
    file and a PNG figure next to it. ``cellnet run --list`` lists the built-in scenes.
``cellnet sweep SCENE [-o FILE] [--address ADDR] [--workers N]``
    Run the parameter grid of the scene's ``[sweep]`` table on Dask (a local cluster by
    default) and gather the points into one HDF5 file; failed points are recorded.
``cellnet compare [STUDY] [-o DIR] [--quick]``
    A discrete-vs-continuum validity study (``homogenisation.compare``): tables and figures
    of error norms against ``l/L_h`` with fitted orders, decay rates and transition lengths.
``cellnet plot FILE [-o PNG]``
    Standard figures of a stored run: profiles at six times and the space-time map of the
    pressure (chains), or the pressure on the cells at the last time (2D tissues).
``cellnet info``
    Versions, numba threading layer and cache location.

Exit codes: 0 success, 2 bad scene or arguments, 3 numerical failure (the partial result is
still written), 1 anything else.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

EXIT_OK, EXIT_ERROR, EXIT_BAD_INPUT, EXIT_NUMERICAL = 0, 1, 2, 3


def _plot(path_png, scene, tissue, result, summary):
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


def cmd_run(args) -> int:
    from . import scene as scenes
    from .storage import save_result
    from .tissue import IntegrationError

    if args.list:
        for name, sc in scenes.BUILTIN_SCENES.items():
            print(f"{name:12s} {sc['description']}")
        return EXIT_OK
    try:
        scene = scenes.load_scene(args.scene)
        tissue = scenes.build_tissue(scene)
    except (ValueError, OSError) as exc:
        print(f"cellnet run: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.output or f"{scene['name']}.h5"
    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder):
        print(f"cellnet run: output folder {folder} does not exist", file=sys.stderr)
        return EXIT_BAD_INPUT
    import numpy as np

    r = scene["run"]
    t_eval = np.linspace(0.0, r["t_end"], r["n_output"])
    status = EXIT_OK
    try:
        result = tissue.simulate((0.0, r["t_end"]), strain0=r["strain0"], t_eval=t_eval,
                                 rtol=r["rtol"])
    except IntegrationError as exc:
        print(f"cellnet run: {exc}", file=sys.stderr)
        result, status = exc.partial, EXIT_NUMERICAL
    summary = scenes.summarise(scene, tissue, result)
    save_result(out, result, network=tissue.network, scene=dict(scene, summary=summary))
    png = os.path.splitext(out)[0] + ".png"
    if not args.no_plot:
        _plot(png, scene, tissue, result, summary)
    if not args.quiet:
        s = result.stats
        print(f"scene            {scene['name']}: {scene['description']}")
        print(f"cells per L_h    {summary['cells_per_L_h']:.4g}")
        print(f"pressure drop    {summary['pressure_drop']:.6g} across the stiffness step")
        print(f"transition len.  {summary['transition_length']:.4g} "
              f"({summary['transition_length_cells']:.3g} cells, "
              f"{summary['transition_length_over_L_h']:.3g} L_h), L_c = -dp / (2 p'(0))")
        print(f"integration      {s['steps']} steps ({s['rejected_steps']} rejected), "
              f"{s['run_seconds']:.3g} s run, {s['compile_seconds']:.3g} s compile/cache load, "
              f"water balance {s['water_balance_error']:.1e}")
        print(f"wrote            {out}" + ("" if args.no_plot else f", {png}"))
    if args.json:
        print(json.dumps(summary))
    return status


def cmd_sweep(args) -> int:
    from . import scene as scenes

    try:
        scene = scenes.load_scene(args.scene)
        if not scene.get("sweep"):
            raise scenes.SceneError("sweep: the scene has no [sweep] table")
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
        for row in report["orders"]:
            shown = ", ".join(f"{k[len('order_'):]} {v:.2f}" for k, v in row.items()
                              if k.startswith("order_") and not k.startswith("order_all"))
            print(f"eta = {row['eta']}: fitted orders in l/L_h: {shown}")
        print("wrote " + ", ".join(str(f) for f in report["files"]))
    return EXIT_OK


def cmd_plot(args) -> int:
    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    try:
        f = h5py.File(args.file, "r")
    except OSError as exc:
        print(f"cellnet plot: cannot read {args.file}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    with f:
        t = f["t"][...]
        p = f["pressure"][...]
        V = f["volume"][...]
        dim = f["network/position"].shape[1] if "network" in f else 1
        pos = f["network/position"][...] if "network" in f else None
    out = args.output or os.path.splitext(args.file)[0] + "_plot.png"
    if dim == 1:
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
        x = np.nancumsum(V, axis=1) - 0.5 * V  # current cell centres
        for i in np.unique(np.linspace(0, t.size - 1, 6).astype(int)):
            ax1.plot(x[i], p[i], label=f"t = {t[i]:.3g}")
        ax1.set(xlabel="position", ylabel="turgor pressure p")
        ax1.legend(fontsize=8)
        mesh = ax2.pcolormesh(np.arange(p.shape[1]), t, p, shading="auto")
        ax2.set(xlabel="cell index", ylabel="time", title="pressure")
        fig.colorbar(mesh, ax=ax2)
    else:
        fig, ax = plt.subplots(figsize=(6, 5), constrained_layout=True)
        sc = ax.scatter(pos[:, 0], pos[:, 1], c=p[-1], s=20)
        ax.set(aspect="equal", title=f"pressure at t = {t[-1]:.3g}")
        fig.colorbar(sc, ax=ax)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    if not args.quiet:
        print(f"wrote {out}")
    return EXIT_OK


def cmd_info(args) -> int:
    import numba
    import numpy
    import scipy

    from . import __version__

    print(f"cellnet {__version__}")
    print(f"python {sys.version.split()[0]}, numpy {numpy.__version__}, "
          f"scipy {scipy.__version__}, numba {numba.__version__}")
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="cellnet", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command")
    run = sub.add_parser("run", help="run a scene (default: the built-in default scene)")
    run.add_argument("scene", nargs="?", default="default",
                     help="built-in scene name or TOML file (default: %(default)s)")
    run.add_argument("-o", "--output", help="HDF5 output file (default: SCENE.h5)")
    run.add_argument("--list", action="store_true", help="list the built-in scenes")
    run.add_argument("--no-plot", action="store_true", help="do not write the PNG figure")
    run.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    run.add_argument("--json", action="store_true", help="print the summary as JSON")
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
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    handler = {"run": cmd_run, "sweep": cmd_sweep, "compare": cmd_compare,
               "plot": cmd_plot, "info": cmd_info}[args.command]
    try:
        return handler(args)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
