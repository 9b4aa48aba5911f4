"""The ``cellnet`` command.

``cellnet run [SCENE] [-o FILE] [--checkpoint-every N] [--restart CKPT] [-q]``
    Run a scene (a built-in name or a TOML file; default: the built-in ``default`` chain),
    print a summary, write the HDF5 file and a PNG figure next to it.
    ``--checkpoint-every N`` writes ``RUN.ckpt.h5`` for ``-o RUN.h5`` (the output name with
    ``.h5`` replaced by ``.ckpt.h5``) every ``N`` accepted steps (chain and network models;
    atomically replaced, with the scene in ``RUN.ckpt.json``); ``--restart RUN.ckpt.h5``
    continues such a run bit for bit (the scene is read from the ``.json`` beside the
    checkpoint unless given; a warning says so when the scene's TOML file has changed
    since). A refused restart writes nothing. The checkpoint is removed once the result
    file is written. The output is checked to be writable before any work. A comparison
    scene also writes its tables and figures into the folder ``RUN_study/``.
    ``cellnet run --list`` lists the built-in scenes.
``cellnet sweep SCENE [-o FILE] [--address ADDR] [--workers N]``
    Run the parameter grid of the scene's ``[sweep]`` table on Dask (a local cluster by
    default) and gather the points into one HDF5 file; failed points are recorded.
``cellnet compare [STUDY] [-o DIR] [--quick] [--h H ...] [--eta ETA ...] [--set K=V]``
    A discrete-vs-continuum validity study (``homogenisation.compare``; ``--help`` lists the
    studies and their knobs): the error in words for each cell size, tables (with each
    column's meaning in ``STUDY_columns.csv``) and figures of error norms against ``l/L_h``
    with fitted orders. ``cellnet compare tissue --tissue SCENE`` compares your own chain
    or network scene (network and stiffness field) with the continuum. ``cellnet compare
    field [--dim 3] [--set seeds=N]`` runs 2D (3D) tissues against the 2D (3D) continuum.
``cellnet plot FILE [-o PNG]``
    Standard figures of a stored run: profiles at six times and the space-time map of the
    pressure (chains, rods), the pressure on the cells (2D tissues), the stress profiles and
    maps (cylinder; profiles over time and the elongation rate for a dynamic one), the
    steady competition and tip-growth profiles (self-similar, tip), the turgor profiles and
    radii of the hollow sphere (sphere), the convergence table (comparison).
``cellnet plot FILE --field NAME --times T [T ...] [-o PNG]``
    A stored 2D tissue run drawn as its cells, coloured by a stored field at the stored
    times nearest to those asked: a grid of panels, one colour range, one colour bar in the
    field's unit.
``cellnet info``
    Versions, numba threading layer and cache location.
``cellnet bench [ARGS...]``
    The benchmarks of ``cellnet.app.bench`` (when that module is installed).

A progress line over simulated time goes to stderr during chain, network, rod, sphere and
dynamic cylinder runs when stderr is a terminal and the run takes more than
``PROGRESS_DELAY`` seconds (``--progress`` shows it at once, also when stderr is not a
terminal; ``-q`` silences everything but errors; steady solutions and studies have none).
It is a :class:`cellnet.numerics.trackers.ProgressTracker` given to the model's ``simulate`` (the
rod's ``progress`` argument), and checkpoints are a
:class:`cellnet.numerics.trackers.CheckpointTracker`; the result is the same with and without them.

No command destroys what it reads: ``run``, ``sweep``, ``plot`` and ``export`` check every
file they will write before any work (``_output_problem``): its folder exists and takes a new
file, it is none of the command's inputs (the scene, a checkpoint and its scene, the run file,
a label image named in the scene) under any name, its suffix is of its kind (a figure's
``.png``, ``.pdf``, ...; an export's ``.pvd``), and an existing file there is of the kind
written (a cellnet result, a checkpoint, a figure, a ParaView collection), never a scene, an
image or someone else's file. A refusal exits 2 with nothing written.

Exit codes: 0 success, 2 bad scene or arguments (nothing written), 3 numerical failure (the
partial result is still written), 1 anything else.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

EXIT_OK, EXIT_ERROR, EXIT_BAD_INPUT, EXIT_NUMERICAL = 0, 1, 2, 3
#: wall-clock seconds before the progress line appears on a terminal (without --progress):
#: runs that take less show none
PROGRESS_DELAY = 3.0


def _sidecar(checkpoint):
    """The JSON file beside a checkpoint: the scene, the output file, the step count."""
    base = checkpoint[:-3] if checkpoint.endswith(".h5") else checkpoint
    return base + ".json"


def _write_json_atomic(path, data):
    """Write ``data`` as JSON to ``path`` atomically (:func:`cellnet.numerics.files.write_json`)."""
    from cellnet.numerics.files import write_json

    write_json(path, data)


def _source_digest(path):
    """SHA-256 of a scene file's bytes (None when it cannot be read)."""
    import hashlib

    try:
        with open(path, "rb") as fh:
            return hashlib.sha256(fh.read()).hexdigest()
    except OSError:
        return None


def _describe_file(path):
    """What a file given to ``--restart`` is, when it is not a checkpoint (or None if it is)."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            if "checkpoint" in f.attrs:
                return None
            model = f.attrs.get("model")
    except OSError:
        return f"{path!r} is not an HDF5 file, so not a cellnet checkpoint"
    what = (f"a cellnet result file (model {model!r})" if model is not None
            else "an HDF5 file without a cellnet checkpoint")
    hint = ""
    base = os.path.splitext(path)[0]
    if os.path.exists(base + ".ckpt.h5"):
        hint = f"; did you mean {base + '.ckpt.h5'!r}?"
    return (f"{path!r} is {what}, not a checkpoint (checkpoints are written by "
            f"--checkpoint-every as RUN.ckpt.h5 for -o RUN.h5){hint}")


def _writable_output(out):
    """None if ``out`` can be written (its folder exists and takes a new file), else why."""
    import tempfile

    folder = os.path.dirname(os.path.abspath(out))
    if os.path.isdir(out):
        return f"output {out!r} is an existing folder, not a file name"
    if not os.path.isdir(folder):
        return f"output folder {folder} does not exist"
    try:  # the only sure test: create (and remove) a file where the result will go
        fd, probe = tempfile.mkstemp(prefix=_probe_prefix(out), dir=folder)
        os.close(fd)
        os.remove(probe)
    except OSError as exc:
        return f"cannot write in the output folder {folder} ({exc.strerror or exc})"
    if os.path.exists(out) and not os.access(out, os.W_OK):
        return f"output {out!r} exists and is not writable"
    return None


#: the figure formats ``cellnet plot -o`` writes (matplotlib's, by the file name's suffix)
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".tif", ".tiff", ".eps", ".ps",
                   ".webp")


def _output_problem(outputs, inputs=()):
    """None if every output may be written, else why not (the caller exits 2 before any work).

    ``outputs`` are ``(path, kind)`` with kind ``"result"`` (a cellnet HDF5 result file),
    ``"checkpoint"``, ``"figure"`` (format by suffix), ``"pvd"`` or ``"json"``; ``inputs``
    are ``(path, what)``, the files the command reads (the scene, a checkpoint, a run file,
    an image named in the scene). An output is refused when its folder is missing or takes
    no new file, when it is an existing folder, when it is one of the inputs (the same file
    under any name), when its suffix is not of its kind, or when it exists and is a file of
    another kind (a scene, an image, a checkpoint where a result goes, ...): a command never
    replaces what it reads, nor a file it did not write."""
    def sniff(path):
        try:
            with open(path, "rb") as fh:
                head = fh.read(2048)
        except OSError:
            return "an unreadable file"
        if head.startswith(b"\x89HDF\r\n\x1a\n"):
            import h5py

            try:
                with h5py.File(path, "r") as f:
                    if "checkpoint" in f.attrs:
                        return "checkpoint"
                    return "result" if "model" in f.attrs else "an HDF5 file (not cellnet's)"
            except OSError:
                return "a damaged HDF5 file"
        text = head.lstrip()
        for magic, kind in ((b"\x89PNG", ".png"), (b"%PDF", ".pdf"), (b"\xff\xd8", ".jpg"),
                            (b"%!PS", ".ps"), (b"II*\x00", ".tif"), (b"MM\x00*", ".tif"),
                            (b"RIFF", ".webp"), (b"\x93NUMPY", "a NumPy array (.npy)"),
                            (b"PK\x03\x04", "a zip archive (.npz)")):
            if head.startswith(magic):
                return kind
        if b"<VTKFile" in head:
            return "pvd"
        if b"<svg" in head:
            return ".svg"
        if text.startswith(b"{"):
            return "json"
        return "a text or other file"

    same = {".jpeg": ".jpg", ".tiff": ".tif", ".eps": ".ps"}
    names = {"result": "a cellnet result file", "checkpoint": "a cellnet checkpoint",
             "pvd": "a ParaView collection (.pvd)", "json": "a JSON file"}
    for path, kind in outputs:
        problem = _writable_output(path)
        if problem:
            return problem
        suffix = os.path.splitext(path)[1].lower()
        if kind == "figure" and suffix not in FIGURE_SUFFIXES:
            return (f"output {path!r}: a figure is written as {', '.join(FIGURE_SUFFIXES)} "
                    f"(by the name's suffix), not {suffix or 'a name without suffix'!r}")
        if kind == "pvd" and suffix != ".pvd":
            return f"output {path!r}: the export is a ParaView collection, expected a .pvd name"
        for given, what in inputs:
            if given and os.path.exists(given) and os.path.exists(path) \
                    and os.path.samefile(given, path):
                return (f"output {path!r} is the {what} this command reads ({given}); "
                        "choose another output name (nothing was written)")
        if os.path.isfile(path):
            found = sniff(path)
            wanted = same.get(suffix, suffix) if kind == "figure" else kind
            if found != wanted:
                shown = names.get(found, found if not found.startswith(".") else
                                  f"a {found[1:].upper()} image")
                return (f"output {path!r} exists and is {shown}, not "
                        f"{names.get(kind, 'a figure of its suffix')}; cellnet replaces only "
                        "a file of the kind it writes (remove it or choose another name)")
    return None


def _scene_files(scene):
    """``(path, "file named in the scene")`` for every string of the scene that names an
    existing file (its TOML source, a label image), the inputs a run must not overwrite."""
    found = []

    def walk(value):
        if isinstance(value, dict):
            for v in value.values():
                walk(v)
        elif isinstance(value, (list, tuple)):
            for v in value:
                walk(v)
        elif isinstance(value, str) and value and os.path.isfile(value):
            found.append((value, "scene" if value.endswith(".toml") else
                          "file named in the scene"))
    walk(scene)
    return found


def _probe_prefix(out):
    from cellnet.numerics.files import temporary_prefix

    return temporary_prefix(out)


def _list_scenes():
    """``cellnet run --list``: one line per built-in scene."""
    from .builtin import BUILTIN_SCENES

    for name, sc in BUILTIN_SCENES.items():
        model = sc.get("model", "chain")
        print(f"{name:22s} {model:13s} {sc['description']}")
    return EXIT_OK


def _read_run_scene(args, scenes):
    """The scene, its model object and the checkpoint sidecar (or None) of ``cellnet run``."""
    if args.checkpoint_every is not None and args.checkpoint_every < 1:
        raise scenes.SceneError("--checkpoint-every", f"expected an integer >= 1, got "
                                                      f"{args.checkpoint_every}")
    side = None
    if args.restart is not None:
        if not os.path.exists(args.restart):
            raise scenes.SceneError("--restart", f"no checkpoint {args.restart!r}")
        problem = _describe_file(args.restart)
        if problem:
            raise scenes.SceneError("--restart", problem)
        if os.path.exists(_sidecar(args.restart)):
            try:
                with open(_sidecar(args.restart)) as fh:
                    side = json.load(fh)
                side["scene"]
            except (OSError, ValueError, KeyError, TypeError) as exc:
                raise scenes.SceneError("--restart", f"the scene file beside the checkpoint, "
                                        f"{_sidecar(args.restart)}, is unreadable ({exc}); "
                                        "give the scene on the command line") from exc
    if args.scene is None and side is not None:
        scene, prepared = scenes.load_scene(side["scene"], prepared=True)
        source = side.get("source")
        if source and side.get("source_sha256") and not args.quiet \
                and _source_digest(source) != side["source_sha256"]:
            print(f"cellnet run: warning: {source} has changed since the checkpoint was "
                  f"written; continuing the scene stored with it ({_sidecar(args.restart)})",
                  file=sys.stderr)
    else:  # the model built once, here
        scene, prepared = scenes.load_scene(args.scene or "default", prepared=True)
    return scene, prepared, side


def _output_and_checkpoint(args, scene, side):
    """The output file and the checkpoint file (or None), or an error message."""
    from .registry import adapter

    out = args.output or (side["output"] if side else None) or f"{scene['name']}.h5"
    outputs = [(out, "result")]
    if not args.no_plot:
        outputs.append((os.path.splitext(out)[0] + ".png", "figure"))
    if args.checkpoint_every and args.restart is None:
        ckpt = os.path.splitext(out)[0] + ".ckpt.h5"
        outputs += [(ckpt, "checkpoint"), (_sidecar(ckpt), "json")]
    inputs = _scene_files(scene)
    if args.restart:
        inputs += [(args.restart, "checkpoint"), (_sidecar(args.restart), "checkpoint's scene")]
    problem = _output_problem(outputs, inputs)
    if problem:
        return out, None, problem
    if (args.checkpoint_every or args.restart) and not adapter(scene["model"]).checkpoints:
        return out, None, (f"checkpoints are available for chain and network models, not "
                           f"{scene['model']!r}")
    every = args.checkpoint_every or (side or {}).get("checkpoint_steps")
    checkpoint = None
    if every:
        checkpoint = args.restart or os.path.splitext(out)[0] + ".ckpt.h5"
        # a restart keeps the scene file beside its checkpoint as it is: if the run is
        # refused (another scene), nothing has been overwritten
        if args.restart is None or not os.path.exists(_sidecar(checkpoint)):
            source = scene.get("source")
            _write_json_atomic(_sidecar(checkpoint), {
                "scene": scene, "output": os.path.abspath(out), "checkpoint_steps": int(every),
                "source": source, "source_sha256": _source_digest(source) if source else None})
    return out, (checkpoint, every), None


def _progress(args, scene):
    """The progress line of a run (or None)."""
    from cellnet.numerics.trackers import ProgressTracker

    from . import scene as scenes

    t_end = scenes.simulated_time(scene)
    if not args.quiet and t_end is not None and (args.progress or sys.stderr.isatty()):
        return ProgressTracker(t_end, delay=0.0 if args.progress else PROGRESS_DELAY)
    return None


def _compute_with_progress(args, scenes, scene, prepared, out, checkpointing):
    """Run the scene with its trackers: the progress line, the checkpoints (the one
    :class:`cellnet.numerics.trackers.CheckpointTracker` :func:`cellnet.app.runs.compute`
    makes)."""
    progress = _progress(args, scene)
    checkpoint, every = checkpointing
    try:
        outcome = scenes.compute(scene, prepared=prepared, restart=args.restart,
                                 progress=progress, checkpoint=checkpoint,
                                 checkpoint_steps=int(every) if every else 100,
                                 out_dir=os.path.splitext(out)[0] + "_study")
        if progress is not None and outcome.ok:
            progress(progress.t_end)  # the line ends at 100 % (outputs may end earlier)
        return outcome
    finally:
        if progress is not None:
            progress.close()


def _store_and_report(args, scenes, scene, outcome, out, checkpoint):
    """Write the result (and figure), remove a spent checkpoint, print the summary."""
    from .plots import plot_file
    from .registry import adapter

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
        plotted = adapter(scene["model"]).plot_run(png, scene, outcome)
        if plotted is None:
            plotted = plot_file(out, png)
    if not args.quiet:
        print(f"scene            {scene['name']}: {scene['description']}")
        for line in scenes.summary_lines(scene, outcome):
            print(line)
        print(f"wrote            {out}" + (f", {png}" if plotted else ""))
    if args.json:
        print(json.dumps(outcome.summary))
    return EXIT_OK if outcome.ok else EXIT_NUMERICAL


def cmd_run(args) -> int:
    """``cellnet run``: validate, run, store, plot and summarise one scene."""
    from . import scene as scenes

    if args.list:
        return _list_scenes()
    try:
        scene, prepared, side = _read_run_scene(args, scenes)
    except (ValueError, OSError) as exc:
        print(f"cellnet run: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out, checkpointing, problem = _output_and_checkpoint(args, scene, side)
    if problem:
        print(f"cellnet run: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from cellnet.io.storage import remove_stale_temporaries

    ckpt = checkpointing[0]
    for target in [out] + ([ckpt, _sidecar(ckpt)] if ckpt else []):
        for path in remove_stale_temporaries(target):
            if not args.quiet:
                print(f"cellnet run: removed {path}, left by an interrupted run",
                      file=sys.stderr)
    try:
        outcome = _compute_with_progress(args, scenes, scene, prepared, out, checkpointing)
    except scenes.SceneError as exc:
        print(f"cellnet run: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return _store_and_report(args, scenes, scene, outcome, out, checkpointing[0])


def cmd_sweep(args) -> int:
    """``cellnet sweep``: the scene's ``[sweep]`` grid on Dask, gathered into one file."""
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
        import dask.distributed  # noqa: F401  (the sweep extra)

        from .sweep import run_sweep
    except ImportError as exc:
        print(f"cellnet sweep: needs dask.distributed, the 'sweep' extra ({exc}); install "
              "it with: pip install 'cellnet[sweep]'", file=sys.stderr)
        return EXIT_ERROR
    out = args.output or f"{scene['name']}_sweep.h5"
    problem = _output_problem([(out, "result")], _scene_files(scene))
    if problem:
        print(f"cellnet sweep: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT

    tty = sys.stderr.isatty()

    def progress(done, total):  # one line: rewritten on a terminal, else one per point
        if not args.quiet:
            print(f"\r{done}/{total} points" if tty else f"{done}/{total} points",
                  end="" if tty else "\n", file=sys.stderr, flush=True)

    results = run_sweep(scene, out, address=args.address, n_workers=args.workers,
                        progress=progress)
    failed = [i for i, r in enumerate(results) if not r["ok"]]
    if not args.quiet:
        print(f"{chr(10) if tty else ''}{n_points} points, {len(failed)} failed; wrote {out}")
        for i in failed:
            print(f"  point {i}: {results[i]['error']}")
    return EXIT_OK if not failed else EXIT_NUMERICAL


def _flag_value(study, flag, knob, values):
    """A knob given by a command-line flag: a list for a knob that takes one (its default is
    a list), else the flag's one value."""
    if not isinstance(values, list):
        return values
    if isinstance(study.knobs.get(knob), (tuple, list)):
        return list(values)
    if len(values) != 1:
        raise ValueError(f"{flag}: the {study.name!r} study takes one value ({knob}), got "
                         f"{len(values)}")
    return values[0]


def _compare_params(args, study):
    """The study's knobs given on the command line: its flags (``--h``, ``--eta``,
    ``--axis``, ``--dim``, ``--tissue``, as the table of studies maps them) and ``--set
    KEY=VALUE`` (a JSON value, else the text; a bare name for ``studies`` is a list of one)."""
    params = {}
    flags = {"--h": args.h, "--eta": args.eta, "--axis": args.axis, "--dim": args.dim,
             "--tissue": args.tissue}
    for flag, values in flags.items():
        if values is None:
            continue
        knob = study.flags.get(flag)
        if knob is None:
            able = [n for n, s in _studies().items() if flag in s.flags]
            raise ValueError(f"{flag}: not a knob of the {study.name!r} study (only of "
                             f"{', '.join(able)})")
        params[knob] = _flag_value(study, flag, knob, values)
    for item in args.set or []:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--set: expected KEY=VALUE, got {item!r}")
        try:
            params[key] = json.loads(text)
        except ValueError:
            params[key] = [text] if key == "studies" else text
    for flag, knob in study.flags.items():
        if knob in study.required and params.get(knob) is None:
            what = ("a chain or network scene, a built-in name or a TOML file"
                    if knob == "tissue" else "required")
            raise ValueError(f"{flag}: the {study.name!r} study needs it ({knob}: {what})")
    if study.name == "tissue" and "tissue" in params:
        from .models.comparison import _tissue_of

        params["tissue"] = _tissue_of({"comparison": {"tissue": params["tissue"]}})
    return params


def _studies():
    """The table of validity studies (:data:`homogenisation.studies.STUDIES`), imported on
    use: only ``cellnet compare`` loads homogenisation."""
    from homogenisation.studies import STUDIES

    return STUDIES


def cmd_compare(args) -> int:
    """``cellnet compare``: one discrete-vs-continuum validity study of the table of studies
    (``cellnet compare field --tissue SCENE``: the field study on a scene's tissue)."""
    from homogenisation.compare import run_validity_study  # lazy: optional layer

    studies = _studies()
    if args.study not in studies:
        print(f"cellnet compare: unknown study {args.study!r} (available: "
              f"{', '.join(studies)})", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        problem = None if os.path.isdir(args.output) or not os.path.exists(args.output) \
            else f"output {args.output!r} exists and is not a folder"
        if problem:
            raise ValueError(problem)
        if args.study == "field" and args.tissue:
            report = _compare_field_tissue(args)
        else:
            params = _compare_params(args, studies[args.study])
            report = run_validity_study(args.study, out_dir=args.output, quick=args.quick,
                                        **params)
    except ValueError as exc:
        print(f"cellnet compare: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not args.quiet:
        for line in report.get("summary", []) + report.get("answers", []):
            print(line)
        variable = "l/a (cell size over disc radius)" if args.study == "disc" else "l/L_h"
        for row in report.get("orders", []):
            shown = ", ".join(f"{k[len('order_'):]} {v:.2f}" for k, v in row.items()
                              if k.startswith("order_") and not k.startswith("order_all"))
            label = "".join(f"{key} = {row[key]}: " for key in ("eta", "rim")
                            if row.get(key) is not None)
            print(f"{label}fitted orders in {variable}: {shown}")
        print("wrote " + ", ".join(str(f) for f in report["files"]))
    return EXIT_OK


def scene_tissue(source):
    """The bounded tissue of a scene (``cellnet compare field --tissue SCENE``): the network
    of a network or vertex scene, the outline tissue of a field scene (``domain =
    "tissue"``), with its cell complex (a 2D label image's polygons), made by its tissue
    source. SceneError if the scene names no tissue."""
    from . import scene as scenes
    from .registry import adapter

    sc = scenes.load_scene(source, build=False)  # the tissue alone is built, below
    build = adapter(sc["model"]).build_network
    if build is None:
        raise scenes.SceneError("--tissue", f"{source}: a {sc['model']!r} scene has no tissue "
                                            "(expected a network, vertex or field scene)")
    return build(sc, polygons=True)


def _compare_field_tissue(args):
    """``cellnet compare field --tissue SCENE [--h H ...] [--quick]``: a network scene's
    tissue with its own parameters (:mod:`cellnet.app.tissue_study`), or the soft-patch study
    on the tissue of a vertex or field scene
    (:func:`homogenisation.field_validity.run_tissue_field_study`)."""
    from homogenisation.field_validity import run_tissue_field_study

    from .tissue_study import scene_tissue_validity  # a network scene: its own tissue

    if args.eta or args.axis is not None or args.dim is not None:
        raise ValueError("--eta, --axis, --dim: not with --tissue (the field study on a "
                         "scene's tissue takes --h, --quick and --set)")
    report = scene_tissue_validity(args.tissue, args.output, h=args.h, quick=args.quick,
                                   settings=args.set)
    if report is not None:
        return report
    if args.set:
        raise ValueError("--set: the study on a vertex or field scene's tissue takes --h and "
                         "--quick")
    options = {"ratios": tuple(args.h)} if args.h else {}
    return run_tissue_field_study(args.output, scene_tissue(args.tissue), quick=args.quick,
                                  **options)


def cmd_plot(args) -> int:
    """``cellnet plot``: the standard figure of a stored run."""
    import h5py

    from .plots import plot_file

    try:
        h5py.File(args.file, "r").close()
    except OSError as exc:
        print(f"cellnet plot: cannot read {args.file}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.output or os.path.splitext(args.file)[0] + "_plot.png"
    problem = _output_problem([(out, "figure")], [(args.file, "run file")])
    if problem:
        print(f"cellnet plot: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from .plots import is_sweep_file, plot_sweep

    if is_sweep_file(args.file):  # a summary quantity (--field) against the swept key
        if args.times is not None:
            print("cellnet plot: a sweep is drawn against its swept parameter: --field "
                  "names the summary quantity, without --times", file=sys.stderr)
            return EXIT_BAD_INPUT
        try:
            plot_sweep(args.file, out, args.field)
        except ValueError as exc:
            print(f"cellnet plot: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if not args.quiet:
            print(f"wrote {out}")
        return EXIT_OK
    if (args.field is None) != (args.times is None):
        print("cellnet plot: --field and --times go together (a field drawn on the cells "
              "at those times)", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.field is not None:
        from .plots import FieldPlotError, plot_field_file

        try:
            plot_field_file(args.file, out, args.field, args.times)
        except FieldPlotError as exc:
            print(f"cellnet plot: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
    elif not plot_file(args.file, out):
        print(f"cellnet plot: nothing to draw in {args.file}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not args.quiet:
        print(f"wrote {out}")
    return EXIT_OK


def cmd_export(args) -> int:
    """``cellnet export``: a stored tissue run as a ParaView time series (``.pvd`` + ``.vtu``):
    the model's adapter (``vtk_frames``) says what to write: the cells rebuilt from the
    stored scene, their stored fields and, for a deforming tissue, the vertex positions; its
    optional ``vtk_extra`` writes further series beside them (a vertex run's walls)."""
    import h5py

    from cellnet.io.export import write_vtk

    from .plots import read_run
    from .registry import MODELS, adapter, models_with

    try:
        model, data = read_run(args.file)
        with h5py.File(args.file, "r") as f:
            scene = json.loads(f.attrs.get("scene", "{}"))
        if not isinstance(scene, dict):
            raise ValueError(f"expected a JSON table, got {type(scene).__name__}")
    except OSError as exc:
        print(f"cellnet export: cannot read {args.file}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as exc:  # the stored scene (attribute 'scene') is not a JSON table
        print(f"cellnet export: {args.file}: its stored scene (attribute 'scene') is not "
              f"readable JSON ({exc})", file=sys.stderr)
        return EXIT_BAD_INPUT
    if model not in MODELS or adapter(model).vtk_frames is None:
        able = models_with("vtk_frames")
        print(f"cellnet export: {args.file} is a run of model {model!r}; only runs of "
              f"{', '.join(repr(m) for m in able)} (tissues built from geometry) can be "
              "exported", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.output or os.path.splitext(args.file)[0] + ".pvd"
    extra = adapter(model).vtk_extra
    outputs = [(out, "pvd")] + ([(os.path.splitext(out)[0] + "_walls.pvd", "pvd")]
                                if extra is not None else [])
    tif = getattr(args, "tif", None)
    tif_path = os.path.splitext(out)[0] + f"_{tif}.tif" if tif else None
    if tif:
        outputs.append((tif_path, "figure"))  # an image: refused over another kind of file
    problem = _output_problem(outputs, [(args.file, "run file")] + _scene_files(scene))
    if problem:
        print(f"cellnet export: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        geometry, t, fields, points = adapter(model).vtk_frames(scene, data)
        if tif:
            _check_tif(geometry, fields, tif)
        # the further series first: a refusal of either leaves nothing written
        series = [] if extra is None else extra(scene, data, out)
    except ValueError as exc:
        print(f"cellnet export: {args.file} cannot be exported: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:  # write_vtk checks what it writes (a damaged mesh) before its first file
        series.insert(0, (write_vtk(out, geometry, fields, times=t, points=points), fields))
        if tif:
            from cellnet.io.export import write_label_tiff

            series.append(([write_label_tiff(tif_path, geometry, fields[tif], times=t)],
                           [tif]))
    except ValueError as exc:
        print(f"cellnet export: {args.file} cannot be exported: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not args.quiet:
        for files, names in series:
            print(f"wrote {files[-1]} ({len(files) - 1} frames, fields {', '.join(names)})")
    return EXIT_OK


def _check_tif(geometry, fields, name):
    """``cellnet export --tif FIELD``: a label-image run that stores FIELD (ValueError)."""
    if not hasattr(geometry, "labels"):
        raise ValueError("--tif: only runs on a 3D label image are written on its voxels "
                         "(this run's cells are polygons or polyhedra)")
    if name not in fields:
        raise ValueError(f"--tif: {name!r} is not a stored cell field (available: "
                         f"{', '.join(fields) or 'none'})")


def cmd_info(args) -> int:
    """``cellnet info``: versions, numba threading layer and cache location."""
    import h5py
    import numba
    import numpy
    import scipy

    from cellnet import __version__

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
    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # cellnet/
    cache = numba.config.CACHE_DIR or os.path.join(package, "__pycache__")
    print(f"numba cache {cache}")
    return EXIT_OK


def cmd_bench(args) -> int:
    """``cellnet bench``: the quick benchmarks of :mod:`cellnet.app.bench`."""
    import importlib
    import importlib.util

    if importlib.util.find_spec("cellnet.app.bench") is None:
        print("cellnet bench: the benchmark module cellnet/bench.py is not installed in this "
              "checkout", file=sys.stderr)
        return EXIT_ERROR
    bench = importlib.import_module("cellnet.app.bench")
    rc = bench.main(list(args.args))
    return int(rc or 0)


def _add_run_parser(sub):
    """The options of ``cellnet run``."""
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


def _parser(with_studies=False):
    """The argument parser of the ``cellnet`` command (``with_studies``: list the validity
    studies in ``cellnet compare --help``)."""
    parser = argparse.ArgumentParser(prog="cellnet", description=__doc__.splitlines()[0],
                                     epilog="exit codes: 0 ok, 2 bad input, 3 numerical "
                                            "failure (partial output written), 1 other")
    sub = parser.add_subparsers(dest="command")
    _add_run_parser(sub)
    sweep = sub.add_parser("sweep", help="run a scene's parameter grid on Dask")
    sweep.add_argument("scene", help="built-in scene name or TOML file with a [sweep] table")
    sweep.add_argument("-o", "--output", help="HDF5 output (default: NAME_sweep.h5)")
    sweep.add_argument("--address", help="scheduler address of an existing Dask cluster")
    sweep.add_argument("--workers", type=int, default=2, help="local cluster workers")
    sweep.add_argument("-q", "--quiet", action="store_true")
    studies = ""
    if with_studies:  # only for the compare command: other runs never load homogenisation
        studies = "studies:\n" + "\n".join(f"  {name:12s} {s.line}"
                                            for name, s in _studies().items())
    compare = sub.add_parser(
        "compare", help="discrete-vs-continuum validity study",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Discrete cells against the continuum: the error in words per cell "
                    "size, tables (with each column's meaning in <study>_columns.csv) and "
                    "figures in the output folder.",
        epilog=studies)
    compare.add_argument("study", nargs="?", default="competition",
                         help="validity study (default: %(default)s; list below)")
    compare.add_argument("-o", "--output", default=".", help="output folder")
    compare.add_argument("--quick", action="store_true", help="fewer resolutions")
    compare.add_argument("--h", type=float, nargs="+", metavar="H",
                         help="cell sizes l/L_h (competition, tip) or l/a (disc)")
    compare.add_argument("--eta", type=float, nargs="+", metavar="ETA",
                         help="softenings (competition: several; tip: one)")
    compare.add_argument("--set", action="append", metavar="KEY=VALUE",
                         help="any other knob of the study (JSON value), e.g. --set k=2")
    compare.add_argument("--tissue", metavar="SCENE",
                         help="tissue study: a chain or network scene; field study: a "
                              "network, vertex or field scene whose tissue is compared "
                              "(name or TOML file)")
    compare.add_argument("--axis", type=int, help="tissue study: axis of the stiffness field")
    compare.add_argument("--dim", type=int, choices=(2, 3),
                         help="field study: 2D or 3D tissues (default 2)")
    compare.add_argument("-q", "--quiet", action="store_true")
    plot = sub.add_parser("plot", help="standard figures of a stored run")
    plot.add_argument("file", help="HDF5 file written by cellnet run")
    plot.add_argument("-o", "--output", help="PNG file (default: FILE_plot.png)")
    plot.add_argument("--field", help="draw a 2D tissue as its cells coloured by this stored "
                      "field (e.g. pressure), with --times (3D: three sections); for a "
                      "sweep file, the summary quantity drawn against the swept parameter")
    plot.add_argument("--times", type=float, nargs="+", metavar="T",
                      help="with --field: one panel per time (the nearest stored output "
                           "time), one shared colour range")
    plot.add_argument("-q", "--quiet", action="store_true")
    export = sub.add_parser("export", help="a stored tissue run as a ParaView time series")
    export.add_argument("file", help="HDF5 file written by cellnet run (model network, "
                                     "vertex, field or morphoelastic)")
    export.add_argument("--vtk", action="store_true",
                        help="VTK unstructured grids, a .pvd of .vtu frames (the only format)")
    export.add_argument("-o", "--output", help="the .pvd file (default: FILE.pvd)")
    export.add_argument("--tif", metavar="FIELD",
                        help="label-image runs: also the stored cell field FIELD on the "
                             "image's voxels as a TIFF stack (TZYX) that napari and Fiji "
                             "open, OUTPUT_FIELD.tif")
    export.add_argument("-q", "--quiet", action="store_true")
    sub.add_parser("info", help="versions, threading layer, numba cache location")
    bench = sub.add_parser("bench", help="benchmarks (cellnet.app.bench), arguments passed on")
    bench.add_argument("args", nargs=argparse.REMAINDER)
    return parser


_HANDLERS = {"run": cmd_run, "sweep": cmd_sweep, "compare": cmd_compare, "plot": cmd_plot,
             "export": cmd_export, "info": cmd_info, "bench": cmd_bench}


def main(argv=None) -> int:
    """The ``cellnet`` command; returns the exit code (module docstring)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = _parser(with_studies="compare" in argv[:1])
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
    try:
        return _HANDLERS[args.command](args)
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # noqa: BLE001 - the documented catch-all exit code
        print(f"cellnet {args.command}: unexpected error: {type(exc).__name__}: {exc}",
              file=sys.stderr)
        if os.environ.get("CELLNET_DEBUG"):
            raise
        return EXIT_ERROR


def plot_file(path, png) -> bool:
    """Draw the standard figure of a stored run (:func:`cellnet.app.plots.plot_file`)."""
    from .plots import plot_file as draw

    return draw(path, png)


if __name__ == "__main__":
    sys.exit(main())
