"""Export every fitted model of a calibration run in the file formats other tools read.

Per model ``<name>`` (e.g. ``heikkila``, ``poly3``, ``opencv5``) :func:`export_models` writes,
where the model can be expressed in the format:

* ``<name>.imagecal.txt`` - Mfitvid image calibration. Polynomial angle models are written
  exactly (any order); every other central model is approximated by a third-order angle
  polynomial fitted to the rays of a dense pixel grid, and also by a first-order one (the
  study's "angle per pixel") in ``<name>.poly1.imagecal.txt``. The approximation error (max
  and RMS, pixels and mrad) goes into each file's header, into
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
- camchar issue 3 ("the central models by sampling rays over the image and fitting a
  third-order (and first-order) angle polynomial, with the approximation error written in the
  header comment and the summary").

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
>>> [a["order"] for a in res.fits["heikkila"].imagecal_approximation]
[3, 1]
>>> res.fits["poly3"].imagecal_approximation is None   # written exactly
True
"""

from __future__ import annotations

from pathlib import Path

from camchar.calib.polyangle import PolyAngle
from camchar.io.atomic import check_writable
from camchar.parallel import fork_map

__all__ = ["export_models", "EXPORT_FORMATS", "POLY1_KEY", "approximation_lines"]

#: Formats written per model, in this order (``json`` is left out: calibration.json has the models).
EXPORT_FORMATS = ("imagecal", "opencv", "mrcal", "ros")

#: Grid spacing (px) of the rays an imagecal approximation is fitted to and checked on (the grid
#: includes the last row and column, so the image corners are always checked).
IMAGECAL_STEP_PX = 8.0

#: Key (in the returned dict and in ``files``) of the first-order imagecal of a central model.
POLY1_KEY = "imagecal_poly1"


def _plan(result, formats):
    """``[(model name, key, format, file name, write options)]`` for every file to write."""
    from camchar.calib.formats import FORMATS_FOR_MODEL, output_name

    plan = []
    for name, fr in result.fits.items():
        can = FORMATS_FOR_MODEL(fr.model)
        for fmt in formats:
            if fmt not in can:
                continue
            if fmt == "imagecal" and not isinstance(fr.model, PolyAngle):
                kw = {"step_px": IMAGECAL_STEP_PX}
                plan.append((name, "imagecal", fmt, output_name(name, fmt), {"order": 3, **kw}))
                plan.append((name, POLY1_KEY, fmt, f"{name}.poly1.imagecal.txt", {"order": 1, **kw}))
            else:
                plan.append((name, fmt, fmt, output_name(name, fmt), {}))
    return plan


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
    from camchar.calib.formats import write_model

    out = Path(out_dir)
    formats = tuple(EXPORT_FORMATS if formats is None else formats)
    unknown = [f for f in formats if f not in EXPORT_FORMATS]
    if unknown:
        from camchar.errors import InputError

        raise InputError(f"unknown export format(s) {', '.join(unknown)}; known: {', '.join(EXPORT_FORMATS)}")
    plan = _plan(result, formats)
    for _, _, _, fn, _ in plan:
        check_writable(out / fn, force)
    out.mkdir(parents=True, exist_ok=True)

    def write_all(name):
        done = []
        for n, key, fmt, fn, kw in plan:
            if n != name:
                continue
            try:
                done.append((key, fn, write_model(out / fn, result.fits[name].model, fmt, force=True, **kw), None))
            except Exception as e:  # noqa: BLE001 - one failing format must not lose the others
                done.append((key, fn, None, f"{name}: {fn} not written ({e})"))
        return done

    names = list(result.fits)
    # the models' files are independent: forked workers write them side by side
    per_model = fork_map(write_all, names, workers) if workers > 1 else None
    written: dict[str, dict[str, str]] = {name: {} for name in result.fits}
    approx: dict[str, list] = {}
    for name, done in zip(names, per_model or [write_all(n) for n in names]):
        fr = result.fits[name]
        for key, fn, info, error in done:
            if error:
                result.warnings.append(error)
                continue
            fr.files[key] = fn
            written[name][key] = fn
            for a in info.get("approximation") or []:
                if a and a.get("n_samples"):
                    approx.setdefault(name, []).append({
                        "order": int(a["order"]), "file": fn, "n_samples": int(a["n_samples"]),
                        "max_px": float(a["max_px"]), "rms_px": float(a["rms_px"]),
                        "max_mrad": float(a["max_mrad"]), "rms_mrad": float(a["rms_mrad"])})
    for name, fr in result.fits.items():
        if name in approx:
            fr.imagecal_approximation = approx[name]
    return written


def approximation_lines(result) -> list[str]:
    """One human line per model with an approximated imagecal (for summaries).

    Examples
    --------
    >>> class F: imagecal_approximation = [{"order": 3, "max_px": 0.91, "rms_px": 0.2, "max_mrad": 1.1,
    ...                                     "rms_mrad": 0.12}]
    >>> class R: fits = {"heikkila": F()}
    >>> approximation_lines(R())
    ['heikkila: order 3 max 0.91 px / 1.1 mrad, RMS 0.2 px / 0.12 mrad']
    """
    out = []
    for name, fr in result.fits.items():
        ap = getattr(fr, "imagecal_approximation", None)
        if not ap:
            continue
        parts = [f"order {a['order']} max {a['max_px']:.3g} px / {a['max_mrad']:.3g} mrad, "
                 f"RMS {a['rms_px']:.3g} px / {a['rms_mrad']:.3g} mrad" for a in ap]
        out.append(f"{name}: " + "; ".join(parts))
    return out
