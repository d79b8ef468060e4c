"""Export every fitted model of a calibration run in the file formats other tools read.

Per model ``<name>`` (e.g. ``heikkila``, ``poly3``, ``opencv5``) :func:`export_models` writes,
where the model can be expressed in the format:

* ``<name>.imagecal.txt`` - Mfitvid image calibration. Polynomial angle models are written
  exactly (any order); every other central model is approximated by an angle polynomial
  fitted to the rays of a dense pixel grid, of the lowest odd order (3 to 9,
  :func:`imagecal_order`) that holds the model to :data:`IMAGECAL_TARGET_PX` RMS over the
  image the views covered (or the best order 9 reaches), and also by a first-order one (the
  study's "angle per pixel") in ``<name>.poly1.imagecal.txt``. The approximation error (max
  and RMS, pixels and mrad, whole image and covered image) goes into each file's header, into
  ``result.fits[name].imagecal_approximation`` (so ``calibration.json`` carries it) and into
  the ``camchar calibrate`` summary.
* ``<name>.opencv.yaml`` - OpenCV FileStorage (``camera_matrix``, ``distortion_coefficients``).
* ``<name>.cameramodel`` - mrcal.
* ``<name>.ros.yaml`` - ROS ``camera_info``.

Nothing is overwritten without ``force``: every target is checked before the first file is
written, so a refused export writes nothing. A format that fails for one model is reported in
``result.warnings`` and does not stop the others.

References
----------
- Hobbs, S. E. (2003). Target position and trajectory measurements by videogrammetry.
  Cranfield College of Aeronautics Report 208 (Mfitvid image calibration).

Examples
--------
>>> import tempfile
>>> import numpy as np
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.bundle import synthetic_data
>>> from camchar.calib.calibrate import calibrate
>>> from camchar.targets import Board
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)
>>> rng = np.random.default_rng(1)
>>> poses = np.array([[*rng.normal(0, 0.35, 3), -0.1, -0.07, rng.uniform(0.35, 0.6)] for _ in range(6)])
>>> res = calibrate(synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses, noise_px=0.2),
...                 ["heikkila", "poly3"], cross_validate=False)
>>> files = export_models(res, tempfile.mkdtemp())
>>> sorted(files["heikkila"])
['imagecal', 'imagecal_poly1', 'mrcal', 'opencv', 'ros']
>>> files["poly3"]
{'imagecal': 'poly3.imagecal.txt'}
>>> [a["order"] for a in res.fits["heikkila"].imagecal_approximation]   # order 7 holds it to 0.1 px
[7, 1]
>>> res.fits["poly3"].imagecal_approximation is None   # written exactly
True
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from camchar.calib.polyangle import PolyAngle
from camchar.io.atomic import check_writable
from camchar.parallel import WorkerDied, fork_map

__all__ = ["export_models", "export_fit", "export_targets", "imagecal_order", "EXPORT_FORMATS", "POLY1_KEY",
           "IMAGECAL_TARGET_PX", "imagecal_step_px", "approximation_lines"]

#: Formats written per model, in this order (``json`` is left out: calibration.json has the models).
EXPORT_FORMATS = ("imagecal", "opencv", "mrcal", "ros")

#: Grid spacing (px) of the rays an imagecal approximation is fitted to and checked on (the grid
#: includes the last row and column, so the image corners are always checked), for images of
#: up to :data:`IMAGECAL_MAX_SAMPLES` grid points; larger images get a coarser grid.
IMAGECAL_STEP_PX = 8.0
#: Most grid points (the 8 px grid of a 1032 x 778 image): a polynomial of at most 54 terms
#: needs far fewer, and the fit's cost grows with them (a 1600 x 1200 image at 8 px holds 30000).
IMAGECAL_MAX_SAMPLES = 13000


def imagecal_step_px(image_size) -> float:
    """The grid spacing of :func:`imagecal_order` for an image: :data:`IMAGECAL_STEP_PX`, or
    coarser so that the grid holds about :data:`IMAGECAL_MAX_SAMPLES` points.

    Examples
    --------
    >>> imagecal_step_px((640, 480)), imagecal_step_px((1600, 1200))
    (8.0, 12.2)
    """
    w, h = image_size
    return max(IMAGECAL_STEP_PX, round(float(np.sqrt(w * h / IMAGECAL_MAX_SAMPLES)), 1))

#: The imagecal of a central model holds it to this RMS (px) over the covered image, when an
#: order of :data:`IMAGECAL_ORDERS` can.
IMAGECAL_TARGET_PX = 0.1

#: The orders tried, lowest first (Mfitvid's polynomials are odd in practice: the lens is).
IMAGECAL_ORDERS = (3, 5, 7, 9)

#: Key (in the returned dict and in ``files``) of the first-order imagecal of a central model.
POLY1_KEY = "imagecal_poly1"


def _poly1_name(name: str) -> str:
    """File of the first-order imagecal written beside a central model's third-order one."""
    return f"{name}.poly1.imagecal.txt"


def imagecal_order(model, covered=None, target_px: float = IMAGECAL_TARGET_PX,
                   orders=IMAGECAL_ORDERS, step_px: float | None = None) -> tuple[int, dict]:
    """The lowest order of ``orders`` whose angle polynomial holds ``model`` to ``target_px``
    RMS over the covered image (``covered``: observed pixels; default the whole image), else
    the order that comes closest; with its approximation error (see
    :func:`camchar.calib.formats.imagecal.fit_polyangle`; on a grid every ``step_px``, default
    :func:`imagecal_step_px`) and ``target_px``.

    Examples
    --------
    >>> from camchar.calib import OpenCVFisheye
    >>> fish = OpenCVFisheye((1000, 750), fx=480.0, fy=480.0, cx=499.5, cy=374.5, k1=0.02, k2=-0.005)
    >>> round(fish.field_of_view_deg()["diagonal"])
    146
    >>> order, err = imagecal_order(fish)
    >>> order, round(err["rms_px"], 3)
    (7, 0.038)
    """
    from camchar.calib.formats.imagecal import fit_polyangle

    step_px = imagecal_step_px(model.image_size) if step_px is None else step_px
    best = None
    for order in orders:
        _, err = fit_polyangle(model, order=order, step_px=step_px, covered=covered)
        rms = err.get("covered_rms_px", err["rms_px"])
        if best is None or rms < best[1].get("covered_rms_px", best[1]["rms_px"]):
            best = (order, err)
        if rms <= target_px:
            return order, {**err, "target_px": target_px}
    return best[0], {**best[1], "target_px": target_px}


def _plan(name, model, formats, covered=None):
    """``[(key, format, file name, write options)]`` for every file of one model."""
    from camchar.calib.formats import FORMATS_FOR_MODEL, output_name

    plan = []
    can = FORMATS_FOR_MODEL(model)
    for fmt in formats:
        if fmt not in can:
            continue
        if fmt == "imagecal" and not isinstance(model, PolyAngle):
            kw = {"step_px": imagecal_step_px(model.image_size), "covered": covered}
            order, _ = imagecal_order(model, covered, step_px=kw["step_px"])
            plan.append(("imagecal", fmt, output_name(name, fmt), {"order": order, **kw}))
            plan.append((POLY1_KEY, fmt, _poly1_name(name), {"order": 1, **kw}))
        else:
            plan.append((fmt, fmt, output_name(name, fmt), {}))
    return plan


def _formats(formats) -> tuple[str, ...]:
    formats = tuple(EXPORT_FORMATS if formats is None else formats)
    unknown = [f for f in formats if f not in EXPORT_FORMATS]
    if unknown:
        from camchar.errors import InputError

        raise InputError(f"unknown export format(s) {', '.join(unknown)}; known: {', '.join(EXPORT_FORMATS)}")
    return formats


def export_targets(names, formats=None) -> list[str]:
    """Every file name the export of models ``names`` may write, before they are fitted.

    For checking an output folder before a calibration starts (what a model can be written in
    is known only once it is fitted, so this lists each format, and the first-order imagecal,
    for every name).

    Examples
    --------
    >>> export_targets(["poly3", "heikkila"], formats=["imagecal", "opencv"])
    ['poly3.imagecal.txt', 'poly3.opencv.yaml', 'heikkila.imagecal.txt', 'heikkila.poly1.imagecal.txt',
     'heikkila.opencv.yaml']
    """
    from camchar.calib.formats import output_name

    formats = _formats(formats)
    out = []
    for name in names:
        for fmt in formats:
            out.append(output_name(name, fmt))
            if fmt == "imagecal" and not re.fullmatch(r"poly\d+", name):  # polynomials: written exactly
                out.append(_poly1_name(name))
    return out


def export_fit(fit, out_dir, formats=None) -> tuple[dict[str, str], list[str]]:
    """Write one fitted model in every format of ``formats`` that can express it, overwriting.

    The caller has checked the targets (:func:`export_targets` or :func:`export_models`).
    Sets ``fit.files`` (format key -> file name) and, for a central non-polynomial model,
    ``fit.imagecal_approximation``; so it can run where the fit was made (a worker process)
    and the :class:`~camchar.calib.result.FitResult` carries the outcome back.

    Returns
    -------
    written : dict
        Format key -> file name of each file written.
    errors : list of str
        One message per file that could not be written (the others are written).
    """
    from camchar.calib.formats import write_model

    out = Path(out_dir)
    written, errors, approx = {}, [], []
    for key, fmt, fn, kw in _plan(fit.name, fit.model, _formats(formats), fit.data.pixels):
        try:
            info = write_model(out / fn, fit.model, fmt, force=True, **kw)
        except Exception as e:  # noqa: BLE001 - one failing format must not lose the others
            errors.append(f"{fit.name}: {fn} not written ({e})")
            continue
        fit.files[key] = written[key] = fn
        for a in info.get("approximation") or []:
            if a and a.get("n_samples"):
                approx.append({"order": int(a["order"]), "file": fn, "n_samples": int(a["n_samples"]),
                               "max_px": float(a["max_px"]), "rms_px": float(a["rms_px"]),
                               "max_mrad": float(a["max_mrad"]), "rms_mrad": float(a["rms_mrad"]),
                               **{k: float(a[k]) for k in ("covered_rms_px", "covered_max_px") if k in a},
                               "target_px": IMAGECAL_TARGET_PX if key == "imagecal" else None})
    if approx:
        fit.imagecal_approximation = approx
    return written, errors


def export_models(result, out_dir, force: bool = False, formats=None, workers: int = 1) -> dict[str, dict[str, str]]:
    """Write each fitted model of ``result`` in every export format that can express it.

    Parameters
    ----------
    result : CalibrationResult
        Its fits get ``files`` (format key -> file name) and, for central non-polynomial
        models, ``imagecal_approximation``; failures are appended to ``result.warnings``.
    out_dir : str or Path
        Created if missing.
    force : bool
        Overwrite existing files; without it an existing target raises
        :class:`~camchar.errors.OutputExistsError` before anything is written.
    formats : sequence of str, optional
        Subset of :data:`EXPORT_FORMATS` (default all).
    workers : int
        Worker processes writing the models' files side by side (forked where that is
        safe, see :mod:`camchar.parallel`; 1: in this process).

    Returns
    -------
    dict
        ``{model name: {format key: file name}}``; keys ``imagecal``, ``imagecal_poly1``
        (first-order approximation of a central model), ``opencv``, ``mrcal``, ``ros``.

    References
    ----------
    - Hobbs, S. E. (2003). Cranfield College of Aeronautics Report 208.

    Examples
    --------
    See the module docstring.
    """
    out = Path(out_dir)
    formats = _formats(formats)
    for name, fr in result.fits.items():
        for _, _, fn, _ in _plan(name, fr.model, formats, fr.data.pixels):
            check_writable(out / fn, force)
    out.mkdir(parents=True, exist_ok=True)

    def one(name):
        fr = result.fits[name]
        return (*export_fit(fr, out, formats), fr.imagecal_approximation)

    names = list(result.fits)
    # the models' files are independent: forked workers write them side by side
    written = {}
    for name, got in zip(names, fork_map(one, names, workers)):
        if isinstance(got, WorkerDied):
            result.warnings.append(f"{name}: files not written: the worker process died (also when tried again alone)")
            written[name] = {}
            continue
        files, errors, approx = got
        fr = result.fits[name]
        fr.files.update(files)
        if approx:
            fr.imagecal_approximation = approx
        result.warnings.extend(errors)
        written[name] = files
    return written


def approximation_lines(result) -> list[str]:
    """One human line per model with an approximated imagecal (for summaries).

    Examples
    --------
    >>> class F: imagecal_approximation = [{"order": 5, "max_px": 0.91, "rms_px": 0.2, "max_mrad": 1.1,
    ...                                     "rms_mrad": 0.12, "covered_rms_px": 0.08, "target_px": 0.1}]
    >>> class R: fits = {"fisheye": F()}
    >>> approximation_lines(R())
    ['fisheye: order 5 max 0.91 px / 1.1 mrad, RMS 0.2 px / 0.12 mrad
      (covered image 0.08 px RMS: holds the 0.1 px target)']
    """
    out = []
    for name, fr in result.fits.items():
        ap = getattr(fr, "imagecal_approximation", None)
        if not ap:
            continue
        parts = []
        for a in ap:
            t = (f"order {a['order']} max {a['max_px']:.3g} px / {a['max_mrad']:.3g} mrad, "
                 f"RMS {a['rms_px']:.3g} px / {a['rms_mrad']:.3g} mrad")
            if a.get("target_px") and "covered_rms_px" in a:
                held = "holds" if a["covered_rms_px"] <= a["target_px"] else "misses"
                t += f" (covered image {a['covered_rms_px']:.3g} px RMS: {held} the {a['target_px']:g} px target)"
            parts.append(t)
        out.append(f"{name}: " + "; ".join(parts))
    return out
