"""One ``camchar calibrate`` run, scheduled: inputs to a results folder that is whole or absent.

SYNOPSIS
--------
::

    from camchar.pipeline import run_calibration
    run = run_calibration(["shots/"], "cal", ["heikkila", "poly3"], board=Board("chessboard", 9, 6, 0.026),
                          workers=2, force=True)
    run.result.recommended["model"], run.partial, run.timings_s

The library steps (:func:`camchar.calib.calibrate.prepare`, ``fit_model``, ``assemble``,
:func:`camchar.calib.export.export_fit`, :func:`camchar.detect.batch.detect_one`) know nothing
of processes; this module alone decides what runs where and when (on two cores):

1. The output folder is locked and a staging folder made beside it
   (:func:`camchar.io.staging.staged_output`).
2. Images are searched by forked worker processes (at a lower priority) while this process
   imports what the fits and the exports need (:func:`preload_fitting`: SciPy's optimize
   package, mrcal), so the fit workers forked later inherit it all; a detections file or
   control points are read instead.
3. Heikkilä's fit and the outlier screening, here (every other fit starts from them).
4. Each model's fit, diagnostics and cross-validation, then its files, in a worker process per
   model; ``detections.json`` is written here meanwhile.
5. The comparison (``assemble``), ``calibration.json``; files of a model whose worker died are
   dropped, and the finished folder replaces the old one in one step.

Hence this module imports at its top only what detection needs: SciPy and the fitting modules
are loaded by step 2 (or on first use), never before the detection workers start.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

from camchar.detect.batch import detect_one, detection_set, expand_inputs
from camchar.errors import InputError
from camchar.io.staging import staged_output
from camchar.parallel import WorkerDied, fork_imap, fork_map

__all__ = ["run_calibration", "CalibrationRun", "load_inputs", "detect_views", "fit_and_export", "preload_fitting",
           "DETECT_NICE"]

#: Priority drop of the detection workers while this process imports the fitting modules (on
#: the critical path: the fits wait for them, the detections do not).
DETECT_NICE = 5

#: The files of a calibration folder besides the models' own.
CALIBRATION_FILE, DETECTIONS_FILE = "calibration.json", "detections.json"


@dataclass
class CalibrationRun:
    """What :func:`run_calibration` did: the result, where it is, and the time of each stage.

    ``models`` are the models the run set out to fit (``prepare``'s choice); ``timings_s`` maps
    a stage to seconds: ``inputs`` (reading them, or detecting the images), ``prepare``
    (Heikkilä's fit, the screening), ``fits`` (every other model and every model's files),
    ``save`` (``calibration.json``) and ``commit`` (the folder swapped into place)."""

    result: object
    out: Path
    models: list[str]
    detections: object | None = None
    timings_s: dict[str, float] = field(default_factory=dict)

    @property
    def partial(self) -> bool:
        """True when some views were left out or some model was not fitted (exit code 1)."""
        return bool(self.result.data_summary["rejected"]) or len(self.result.fits) < len(self.models)


def preload_fitting() -> None:
    """Import what the fits and the exports need (SciPy, mrcal, the fitting and format modules),
    for the workers forked later to inherit; a module that fails to import is reported by its
    first real use instead."""
    # numpy.ma: the first np.unique or np.median of every process imports it
    for name in ("camchar.calib.inputs", "camchar.calib.calibrate", "camchar.calib.export", "camchar.calib.formats",
                 "camchar.calib.opencv_fits", "camchar.calib.uncertainty", "mrcal", "numpy.ma"):
        try:
            __import__(name)
        except Exception:  # noqa: BLE001 - said again, with its reason, where it is used
            pass


def detect_views(paths: Iterable[str | Path], board, workers: int = 2,
                 progress: Callable[[Iterable, int], Iterable] | None = None,
                 meanwhile: Callable[[], None] | None = None, max_pixels: int | None = None):
    """Detect ``board`` in every image of ``paths`` (files, folders, globs): a ``DetectionSet``.

    The images are searched by ``workers`` forked processes (at priority
    :data:`DETECT_NICE` below this one's) while ``meanwhile`` runs here; ``progress(iterator,
    total)`` wraps the iterator of finished views. An image whose header declares more than
    ``max_pixels`` (default :data:`camchar.detect.image.DEFAULT_MAX_PIXELS`) is not decoded:
    it is reported unreadable and the others go on."""
    sources = expand_inputs(paths)
    options = {} if max_pixels is None else {"max_pixels": int(max_pixels)}
    found = fork_imap(lambda s: detect_one(s, board, options=options), sources, workers, meanwhile=meanwhile,
                      nice=DETECT_NICE)
    views = list(progress(found, len(sources)) if progress else found)
    return detection_set(board, sources, views, meta={"workers": workers})


def _check_board(dets, board, path) -> None:
    if board is None:
        return
    b = dets.board
    if (b.pattern, b.cols, b.rows) != (board.pattern, board.cols, board.rows):
        raise InputError(f"the detections are of a {b.cols}x{b.rows} {b.pattern} board, not the "
                         f"{board.cols}x{board.rows} {board.pattern} given on the command line", path)
    if abs(b.spacing_m - board.spacing_m) > 1e-9:
        raise InputError(f"the detections file says spacing {b.spacing_m} m, the command line {board.spacing_m} m",
                         path)


def load_inputs(inputs: Sequence[str], board=None, image_size: tuple[int, int] | None = None, workers: int = 2,
                progress: Callable[[Iterable, int], Iterable] | None = None, max_pixels: int | None = None):
    """The observations of a run: ``(CalibData, rejected views, DetectionSet or None)``.

    ``inputs``: one detections ``.json``, one control-point ``.csv`` (``image_size`` where the
    file does not say it), or image files, folders and globs (``board`` needed; detected by
    :func:`detect_views`, the fitting modules loaded meanwhile).

    Raises
    ------
    InputError
        A file that cannot be read, a board that does not match, images without a board.
    """
    inputs = [str(s) for s in inputs]
    if len(inputs) == 1 and inputs[0].lower().endswith(".json"):
        from camchar.calib.inputs import from_detections
        from camchar.detect import load_detections

        dets = load_detections(inputs[0])
        _check_board(dets, board, inputs[0])
        data, rejected = from_detections(dets, inputs[0])
        return data, rejected, dets
    if len(inputs) == 1 and inputs[0].lower().endswith(".csv"):
        from camchar.calib.inputs import read_control_points

        data = read_control_points(inputs[0], image_size)
        if board is not None:
            data.meta["board"] = board
        return data, [], None
    if board is None:
        raise InputError("images need the board: --pattern, --cols, --rows, --spacing")
    dets = detect_views(inputs, board, workers, progress, meanwhile=preload_fitting, max_pixels=max_pixels)
    from camchar.calib.inputs import from_detections

    data, rejected = from_detections(dets, inputs[0])
    data.meta["source"] = ", ".join(inputs)
    return data, rejected, dets


def _expected_cost(name: str) -> int:
    """Rank of a model's fitting time, for scheduling: the splined model, then the polynomial
    angle models by order (their parameters grow with its square), then the rest."""
    if name == "mrcal-splined":
        return 100
    return int(name[4:]) if name.startswith("poly") and name[4:].isdigit() else 0


def fit_and_export(prep, folder: Path, workers: int = 2, meanwhile: Callable[[], None] | None = None):
    """Fit every model of ``prep.models`` and write its files into ``folder``, one worker process
    per model (``meanwhile`` runs here); the run's ``CalibrationResult``, each fit's ``files``
    set and the files that could not be written among its warnings."""
    from camchar.calib.calibrate import DIFF_STEP_PX, assemble, fit_model, fit_rounds
    from camchar.calib.export import export_fit

    def one(name):  # in a worker
        fr, warning = fit_model(prep, name)
        errors = export_fit(fr, folder)[1] if fr is not None else []
        if fr is not None:
            # what the comparison and calibration.json want of it (the bulk of the file's
            # text among it), computed here beside the other fits
            fr.precompute(DIFF_STEP_PX)
        return fr, warning, errors

    first = [meanwhile]  # runs beside the first round only

    def fit_many(names):
        # the slowest fits first, so that no worker is left with a long one at the end
        order = sorted(names, key=_expected_cost, reverse=True)
        got = dict(zip(order, fork_map(one, order, workers, first.pop() if first else None)))
        return [got[n] for n in names]

    # a wide lens may add rounds: the next polynomial order, while it pays
    got = fit_rounds(prep, fit_many)
    res = assemble(prep, {n: g if isinstance(g, WorkerDied) else g[:2] for n, g in got.items()})
    for name, g in got.items():
        if not isinstance(g, WorkerDied) and name in res.fits:
            res.warnings.extend(g[2])
    return res


def _prune(folder: Path, keep: set[str]) -> None:
    """Remove what the run left in ``folder`` beyond ``keep`` (files of a model whose worker died
    half-way, a killed worker's temporary files)."""
    for p in folder.iterdir():
        if p.name not in keep and not p.is_dir():
            p.unlink()


def run_calibration(inputs: Sequence[str], out: str | Path, models: Sequence[str] | None = None, board=None,
                    image_size: tuple[int, int] | None = None, cross_validate: bool = True, workers: int = 2,
                    force: bool = False, progress: Callable[[Iterable, int], Iterable] | None = None,
                    auto: bool | None = None, max_pixels: int | None = None) -> CalibrationRun:
    """Calibrate from ``inputs`` into the folder ``out``: ``calibration.json``, each model's
    files and (from images or a detections file) ``detections.json``.

    Parameters
    ----------
    inputs : sequence of str
        See :func:`load_inputs`.
    out : str or Path
        The results folder, replaced whole (see :func:`camchar.io.staging.staged_output`).
    models : sequence of str, optional
        Model names (default :data:`camchar.calib.names.DEFAULT_MODELS`, and the data may add
        models: see :func:`camchar.calib.calibrate.prepare`).
    board : Board, optional
        Needed for images; checked against a detections file's.
    image_size : (int, int), optional
        For a control-point file that does not say it.
    cross_validate : bool
        Leave-views-out cross-validation of every model.
    workers : int
        Processes for detection and for the fits (>= 1).
    force : bool
        Replace the results of an earlier run in ``out``.
    progress : callable, optional
        ``progress(iterator, total)`` wraps the iterator of detected views (a progress bar).
    auto : bool, optional
        Let the data add models to ``models`` (default: only when ``models`` is None).
    max_pixels : int, optional
        Largest image (pixels, from its header) decoded; larger ones are reported unreadable.

    Returns
    -------
    CalibrationRun

    Raises
    ------
    InputError, OutputExistsError, OutputLocked
        Bad inputs or geometry (nothing written); ``out`` holds results and not ``force``, or
        files camchar did not write; another run is writing ``out``.
    """
    from camchar.calib.names import DEFAULT_MODELS

    if int(workers) < 1:
        raise InputError(f"workers must be at least 1, got {workers}")
    names = list(DEFAULT_MODELS if models is None else models)
    t: dict[str, float] = {}
    with staged_output(out, force, legacy=(CALIBRATION_FILE,), what="camchar calibrate") as stage:
        t0 = time.perf_counter()
        data, rejected, dets = load_inputs(inputs, board, image_size, workers, progress, max_pixels)
        from camchar.calib.calibrate import prepare  # loaded during detection, if there was any

        t1 = time.perf_counter()
        prep = prepare(data, names, rejected=rejected, cross_validate=cross_validate,
                       n_views_total=(len(dets.views) if dets is not None else None),
                       auto=models is None if auto is None else auto)
        t2 = time.perf_counter()

        def save_detections():
            if dets is not None:
                from camchar.detect import save_detections as save

                save(stage / DETECTIONS_FILE, dets, force=True)

        preload_fitting()  # here too when no detection ran beside it: the workers inherit it
        res = fit_and_export(prep, stage, workers, meanwhile=save_detections)
        t3 = time.perf_counter()
        res.save(stage / CALIBRATION_FILE, force=True)
        written = {fn for fr in res.fits.values() for fn in fr.files.values()}
        _prune(stage, {CALIBRATION_FILE, DETECTIONS_FILE} | written)
        t4 = time.perf_counter()
    t.update({"inputs": t1 - t0, "prepare": t2 - t1, "fits": t3 - t2, "save": t4 - t3,
              "commit": time.perf_counter() - t4})
    return CalibrationRun(res, Path(out), list(prep.models), dets, t)
