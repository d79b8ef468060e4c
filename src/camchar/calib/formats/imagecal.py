"""Mfitvid image-calibration files ("imagecal"): reader, writer, and polynomial export.

SYNOPSIS
--------
>>> from importlib.resources import files
>>> from camchar.calib.formats.imagecal import read_imagecal, format_imagecal
>>> src = files("camchar.pose") / "data" / "yellow_dot_first_order.imagecal.txt"
>>> cal = read_imagecal(src)
>>> len(cal.cameras), cal.cameras[0].n_terms, cal.cameras[0].origin
(2, 10, (383.5, 287.5))
>>> format_imagecal(cal) == src.read_text()
True

Layout (Hobbs 2003, as described in the study's file header)::

    # ... comment lines first, each starting with '#'
      NCAM      NCOEF  [more summary fields]
      origin_col origin_row   (repeated for each camera)
      incl_1 az_1  (for each camera)      <- coefficient of u
      incl_2 az_2  ...                    <- coefficient of v
      ... one line per coefficient; the constant a[0] = 0 is not written

with ``u, v`` the direction-corrected column / row offsets from the origin and the higher
terms (inferred) in :func:`camchar.calib.polyangle.monomial_exponents` order. The file stores
neither the image size nor the direction signs: the reader takes the size from a header comment
``image W x H px`` (camchar writes one), else from the origin (``2 * origin + 1``), unless told;
and GIMP signs (column +1, row -1) unless told.

A *non-polynomial* central model is exported by fitting the angle polynomial by least squares
to the rays of a dense pixel grid (:func:`fit_polyangle`); its approximation error (max and
RMS, in pixels and mrad) goes into the header comment and is returned to the caller.

References
----------
- Hobbs, S. E. (2003). Target position and trajectory measurements by videogrammetry.
  Cranfield College of Aeronautics Report 208.
- 2008 Cranfield University MSc thesis (College of Aeronautics): the example file for the Yellow dot
  Eyecam.
"""

from __future__ import annotations

import datetime as _dt
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from camchar.calib.model import CameraModel
from camchar.calib.polyangle import (PolyAngle, angles_from_rays, monomial_exponents, monomials, n_monomials,
                                     rays_from_angles)
from camchar.errors import InputError
from camchar.calib.formats._common import check_image_size
from camchar.io.atomic import atomic_write_text, check_writable
from camchar.io.numbers import parse_number
from camchar.io.textfile import read_text

__all__ = [
    "ImagecalFile", "read_imagecal", "parse_imagecal", "format_imagecal", "write_imagecal",
    "fit_polyangle", "imagecal_from_models", "HEADER_LINES",
]

_SIZE_RE = re.compile(r"\bimage (\d+) x (\d+) px\b")

#: Number of comment lines camchar writes (the study's file has 10).
HEADER_LINES = 10

_INDENT_SUMMARY = "  "
_INDENT = "    "
_SEP = "      "


@dataclass
class ImagecalFile:
    """The content of one imagecal file.

    Attributes
    ----------
    cameras : list of PolyAngle
        One model per camera, in file order.
    header : list of str
        Comment lines (each starting with ``#``, no newline).
    summary_extra : list of str
        Summary-line fields after the two counts, kept verbatim.
    tokens : dict
        ``(line_index, field_index) -> text`` of each number as read, so an unchanged value is
        written back character for character (``2.2E-3`` stays ``2.2E-3``).
    approximation : list of dict
        Per camera, the polynomial approximation error when the camera came from a fit
        (empty dicts otherwise).
    """

    cameras: list[PolyAngle]
    header: list[str] = field(default_factory=list)
    summary_extra: list[str] = field(default_factory=list)
    tokens: dict = field(default_factory=dict)
    approximation: list[dict] = field(default_factory=list)


# --- reading ------------------------------------------------------------------------------
#: Largest |angle| (rad) a camera's polynomial may give inside its image: beyond a full turn
#: the coefficients are a typing slip, not a lens (a 190 degree lens reaches 1.66 rad).
MAX_ANGLE_RAD = 2 * np.pi


def _number(tok: str, path, lineno: int, what: str, limit: float = 1e3) -> float:
    return parse_number(tok, what, path, lineno, limit=limit)


def _check_angles(cam: PolyAngle, path, line) -> None:
    """Refuse a camera whose polynomial gives non-finite or impossible angles inside the image."""
    w, h = cam.image_size
    cols, rows = np.meshgrid(np.linspace(-0.5, w - 0.5, 9), np.linspace(-0.5, h - 0.5, 9))
    ang = cam.angles(np.column_stack([cols.ravel(), rows.ravel()]))
    worst = float(np.max(np.abs(ang))) if np.all(np.isfinite(ang)) else np.inf
    if worst > MAX_ANGLE_RAD:
        raise InputError(f"the coefficients give angles up to {worst:.3g} rad inside the {w} x {h} image "
                         f"(more than {MAX_ANGLE_RAD:.3g}); a coefficient is wrong", path, line)


def parse_imagecal(text: str, path=None, image_size=None, col_sign: int = 1, row_sign: int = -1) -> ImagecalFile:
    """Parse imagecal text.

    Parameters
    ----------
    text : str
        File content.
    path : str or Path, optional
        Named in error messages.
    image_size : (int, int), optional
        ``(width, height)``; default ``round(2 * origin + 1)`` of the first camera.
    col_sign, row_sign : {+1, -1}
        Direction corrections (not stored in the file; GIMP pixels: +1, -1).

    Returns
    -------
    ImagecalFile

    Examples
    --------
    >>> t = "# one camera, first order\\n 1 2\\n 10 20\\n 0.0 1e-3\\n 2e-3 0.0\\n"
    >>> cam = parse_imagecal(t).cameras[0]
    >>> cam.az_coeffs.tolist(), cam.el_coeffs.tolist(), cam.image_size
    ([0.001, 0.0], [0.0, 0.002], (21, 41))
    """
    lines = text.splitlines()
    header: list[str] = []
    i = 0
    while i < len(lines) and lines[i].lstrip().startswith("#"):
        header.append(lines[i])
        i += 1
    data = [(n + 1, ln) for n, ln in enumerate(lines) if n >= i and ln.strip()]
    for n, ln in data:
        if ln.lstrip().startswith("#"):
            raise InputError("comment line after the data starts (all '#' lines must come first)", path, n)
    if not data:
        raise InputError("no summary line (number of cameras, number of coefficients) after the comments",
                         path, len(lines) or None)
    tokens: dict = {}
    n0, summary = data[0]
    f = summary.split()
    if len(f) < 2:
        raise InputError(f"summary line needs the number of cameras and of coefficients, found {len(f)} field(s)",
                         path, n0)
    try:
        ncam, ncoef = int(f[0]), int(f[1])
    except ValueError:
        raise InputError(f"summary line: counts must be integers, got {f[0]!r} {f[1]!r}", path, n0) from None
    if ncam > 64 or ncoef > 1000:
        raise InputError(f"summary line: {ncam} cameras and {ncoef} coefficients is not an imagecal file", path, n0)
    if ncam < 1 or ncoef < 1:
        raise InputError(f"summary line: need at least 1 camera and 1 coefficient, got {ncam} and {ncoef}", path, n0)
    if len(data) < 2:
        raise InputError("missing the origin line", path, n0)
    n1, oline = data[1]
    of = oline.split()
    if len(of) != 2 * ncam:
        raise InputError(f"origin line needs {2 * ncam} values (origin_col origin_row for {ncam} camera(s)), "
                         f"found {len(of)}", path, n1)
    origins = [_number(t, path, n1, "origin", limit=1e5) for t in of]
    for k, t in enumerate(of):
        tokens[(1, k)] = t
    coef_lines = data[2:]
    if len(coef_lines) != ncoef:
        where = coef_lines[-1][0] if coef_lines else n1
        raise InputError(f"summary line says {ncoef} coefficient lines, found {len(coef_lines)}", path, where)
    el = np.zeros((ncam, ncoef))
    az = np.zeros((ncam, ncoef))
    for c, (n, ln) in enumerate(coef_lines):
        cf = ln.split()
        if len(cf) != 2 * ncam:
            raise InputError(
                f"coefficient line {c + 1} needs {2 * ncam} values (inclination, azimuth for {ncam} camera(s)), "
                f"found {len(cf)}",
                path, n,
            )
        for k, t in enumerate(cf):
            v = _number(t, path, n, f"coefficient {c + 1}")
            tokens[(2 + c, k)] = t
            (el if k % 2 == 0 else az)[k // 2, c] = v
    if image_size is None:  # camchar writes it in the header; else assume a centred origin
        hit = next((m for m in (_SIZE_RE.search(h) for h in header) if m), None)
        if hit:
            image_size = (int(hit.group(1)), int(hit.group(2)))
    if image_size is None:
        image_size = (int(round(2 * origins[0] + 1)), int(round(2 * origins[1] + 1)))
        if image_size[0] <= 0 or image_size[1] <= 0:
            raise InputError(f"cannot infer the image size from origin {origins[:2]}; give image_size", path, n1)
    image_size = check_image_size(image_size, path, n1)
    cams = []
    for k in range(ncam):
        try:
            cams.append(PolyAngle(image_size, az[k], el[k], origin=(origins[2 * k], origins[2 * k + 1]),
                                  col_sign=col_sign, row_sign=row_sign,
                                  meta={"source": str(path) if path else None, "camera": k}))
        except InputError as e:
            raise InputError(e.message, path, n1) from None
        _check_angles(cams[-1], path, coef_lines[0][0])
    return ImagecalFile(cams, header, f[2:], tokens, [{} for _ in cams])


def read_imagecal(path, image_size=None, col_sign: int = 1, row_sign: int = -1) -> ImagecalFile:
    """Read an imagecal file (see :func:`parse_imagecal`); errors name the file and line."""
    text = read_text(path, "imagecal")
    return parse_imagecal(text, path, image_size=image_size, col_sign=col_sign, row_sign=row_sign)


# --- writing ------------------------------------------------------------------------------
def _fmt(v: float) -> str:
    """Shortest text that reads back to the same double (``-0.0`` kept)."""
    return repr(float(v))


def _tok(cal: ImagecalFile, key, v: float) -> str:
    t = cal.tokens.get(key)
    if t is not None:
        try:
            tv = float(t)
            if tv == v and np.signbit(tv) == np.signbit(v):
                return t
        except ValueError:
            pass
    return _fmt(v)


def _standard_signs(cam: PolyAngle) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients re-expressed for the file's column +1 / row -1 convention."""
    ex = cam.exponents
    fac = (float(cam.col_sign) ** ex[:, 0]) * (float(-cam.row_sign) ** ex[:, 1])
    return cam.az_coeffs * fac, cam.el_coeffs * fac


def format_imagecal(cal: ImagecalFile) -> str:
    """Text of an imagecal file (inverse of :func:`parse_imagecal`)."""
    cams = cal.cameras
    if not cams:
        raise InputError("an imagecal file needs at least one camera")
    ncoef = max(c.n_terms for c in cams)
    lines = list(cal.header)
    for h in lines:
        if not h.lstrip().startswith("#"):
            raise InputError(f"imagecal header lines must start with '#': {h!r}")
    lines.append(_INDENT_SUMMARY + _SEP.join([str(len(cams)), str(ncoef)] + list(cal.summary_extra)))
    ov = []
    for k, c in enumerate(cams):
        ov += [_tok(cal, (1, 2 * k), c.origin[0]), _tok(cal, (1, 2 * k + 1), c.origin[1])]
    lines.append(_INDENT + _SEP.join(ov))
    coeffs = []
    for c in cams:
        a, b = _standard_signs(c)
        coeffs.append((np.pad(a, (0, ncoef - a.size)), np.pad(b, (0, ncoef - b.size))))
    for j in range(ncoef):
        row = []
        for k, (a, b) in enumerate(coeffs):
            row += [_tok(cal, (2 + j, 2 * k), b[j]), _tok(cal, (2 + j, 2 * k + 1), a[j])]
        lines.append(_INDENT + _SEP.join(row))
    return "\n".join(lines) + "\n"


def write_imagecal(path, cal: ImagecalFile, force: bool = False) -> Path:
    """Write ``cal`` atomically; refuses to overwrite unless ``force``."""
    check_writable(path, force)
    return atomic_write_text(path, format_imagecal(cal), force=force)


# --- polynomial approximation of any central model --------------------------------------
def ray_angle(a, b):
    """Angle between rays, accurate near zero (atan2 of cross and dot products)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


_RAY_CACHE: dict = {}


def _grid_key(model: CameraModel, step_px: float) -> tuple:
    """The key of one model's grid in the caches below."""
    return type(model).__name__, repr(model.to_dict()), float(step_px)


def _remember(cache: dict, key, value, size: int):
    """``value`` kept under ``key`` in ``cache``, the oldest entries dropped beyond ``size``."""
    while len(cache) >= size:
        cache.pop(next(iter(cache)))
    cache[key] = value
    return value


def grid_rays(model: CameraModel, step_px: float):
    """Pixels of a grid every ``step_px`` over the image (valid rays only), their rays, and
    the angle one pixel spans there (geometric mean of the x and y steps).

    The last few grids are kept: export fits the same model's rays at several orders."""
    w, h = model.image_size
    key = _grid_key(model, step_px)
    if key not in _RAY_CACHE:
        cols = np.unique(np.append(np.arange(0.0, w - 0.5, step_px), w - 1.0))
        rows = np.unique(np.append(np.arange(0.0, h - 0.5, step_px), h - 1.0))
        cc, rr = np.meshgrid(cols, rows)
        px = np.stack([cc.ravel(), rr.ravel()], axis=-1)
        rays = model.unproject(px)
        ok = np.all(np.isfinite(rays), axis=1) & (rays[:, 2] > 1e-6)
        px, rays = px[ok], rays[ok]
        ax = ray_angle(model.unproject(px + [1.0, 0.0]), rays)
        ay = ray_angle(model.unproject(px + [0.0, 1.0]), rays)
        _remember(_RAY_CACHE, key, (px, rays, np.sqrt(ax * ay)), 4)
    return _RAY_CACHE[key]


def fit_polyangle(model: CameraModel, order: int = 3, step_px: float = 4.0,
                  covered: np.ndarray | None = None) -> tuple[PolyAngle, dict]:
    """Least-squares angle polynomial of ``order`` approximating a central camera model.

    Rays of a dense pixel grid (every ``step_px`` pixels over the whole image) are turned
    into azimuth / inclination and fitted with the monomials of the direction-corrected
    offsets from the pixel that sees along the optical axis.

    Parameters
    ----------
    model : CameraModel
        Any central model.
    order : int
        Total degree (1 = angle per pixel, 3 = Mfitvid's usual cubic).
    step_px : float
        Grid spacing.
    covered : (N, 2) ndarray, optional
        Observed pixels of the calibration: the error is also given over the grid points in
        the cells of a 10 x 10 image grid that hold observations (the image the views covered).

    Returns
    -------
    poly : PolyAngle
    error : dict
        ``order``, ``n_terms``, ``n_samples``, ``max_px``, ``rms_px`` (reprojection of the
        polynomial's rays through ``model``), ``max_mrad``, ``rms_mrad`` (angle between rays);
        with ``covered``, also ``covered_max_px`` and ``covered_rms_px``.

    References
    ----------
    - Hobbs, S. E. (2003). Target position and trajectory measurements by videogrammetry.
      Cranfield College of Aeronautics Report 208 (polynomial image calibration); central
      models are converted to it here by sampling rays over the image.

    Examples
    --------
    >>> from camchar.calib import PinholeBrown
    >>> cam = PinholeBrown((768, 576), fx=1000.0, fy=1000.0, cx=383.5, cy=287.5)
    >>> poly, err = fit_polyangle(cam, order=3)
    >>> round(float(poly.az_coeffs[0]) * 1000, 3), round(err["max_px"], 2), round(err["rms_mrad"], 3)
    (0.999, 0.91, 0.12)
    >>> round(fit_polyangle(cam, order=1)[1]["max_px"], 1)  # angle per pixel: ~18 px off at 21 deg
    18.1
    """
    if order < 1:
        raise InputError(f"polynomial order must be at least 1, got {order}")
    # export asks for the same fit twice (choosing the order, then writing the file)
    key = (repr(model.to_dict()), int(order), float(step_px),
           None if covered is None else np.asarray(covered, float).tobytes())
    if key not in _FIT_CACHE:
        _remember(_FIT_CACHE, key, _fit_polyangle(model, order, step_px, covered), 8)
    poly, err = _FIT_CACHE[key]
    return poly, dict(err)


_FIT_CACHE: dict = {}

#: The angle polynomials of one grid are solved from one design up to this order (or the order
#: asked, if higher): the monomials of a lower order are its leading columns, so every order that
#: export tries comes from the same monomials and Gram matrix.
DESIGN_ORDER = 9

_DESIGN_CACHE: dict = {}


def _design(model: CameraModel, step_px: float, order: int):
    """``(origin, scale, M, solve)`` of the least-squares angle fit on ``grid_rays(model, step_px)``:
    the pixel seeing along the optical axis, the offset scale, the monomials ``M`` of the scaled
    offsets up to at least ``order``, and ``solve(n_terms)``, the least-squares coefficients
    ``(n_terms, 2)`` (azimuth, inclination) of the first ``n_terms`` columns (from one Gram matrix
    of ``M``; by :func:`numpy.linalg.lstsq` where those columns are dependent)."""
    key = _grid_key(model, step_px)
    if key in _DESIGN_CACHE and _DESIGN_CACHE[key][0] >= order:
        return _DESIGN_CACHE[key][1]
    origin = np.asarray(model.project(np.array([0.0, 0.0, 1.0])), dtype=float)
    if not np.all(np.isfinite(origin)):
        raise InputError(f"{model.name}: the optical axis does not reach the image; cannot fit an angle polynomial")
    px, rays, _ = grid_rays(model, step_px)
    w, h = model.image_size
    top = max(order, DESIGN_ORDER)
    nt = min(n_monomials(top), px.shape[0] // 3)
    template = PolyAngle((w, h), np.zeros(1), np.zeros(1), origin=tuple(origin))
    scale = max(w, h) / 2.0  # conditioning: solve in offsets / scale
    M = monomials(template.offsets(px) / scale, monomial_exponents(nt))
    ang = angles_from_rays(rays)
    gram, rhs = M.T @ M, M.T @ ang

    def solve(n: int) -> np.ndarray:
        # Normal equations of the leading n columns, then one step of iterative refinement
        # (Bjorck, Numerical Methods for Least Squares Problems, SIAM 1996): as accurate as a
        # QR solution for these well-scaled monomials (condition about 1e4 up to order 9), at
        # a fraction of its cost.
        g, m = gram[:n, :n], M[:, :n]
        try:
            x = np.linalg.solve(g, rhs[:n])
            x += np.linalg.solve(g, m.T @ (ang - m @ x))
        except np.linalg.LinAlgError:
            x = np.full((n, 2), np.nan)
        if np.all(np.isfinite(x)):
            return x
        return np.linalg.lstsq(m, ang, rcond=None)[0]  # nearly dependent columns

    return _remember(_DESIGN_CACHE, key, (top, (origin, scale, M, solve)), 4)[1]


def _fit_polyangle(model: CameraModel, order: int, step_px: float, covered) -> tuple[PolyAngle, dict]:
    w, h = model.image_size
    if isinstance(model, PolyAngle) and model.order <= order:
        return model, {"order": model.order, "n_terms": model.n_terms, "n_samples": 0,
                       "max_px": 0.0, "rms_px": 0.0, "max_mrad": 0.0, "rms_mrad": 0.0}
    px, rays, pixel_angle = grid_rays(model, step_px)
    nt = n_monomials(order)
    if px.shape[0] < 3 * nt:
        raise InputError(f"{model.name}: too few valid rays ({px.shape[0]}) to fit {nt} terms")
    origin, scale, M, solve = _design(model, step_px, order)
    M = M[:, :nt]
    sol = solve(nt)
    fac = scale ** monomial_exponents(nt).sum(axis=1)
    az, el = sol[:, 0] / fac, sol[:, 1] / fac
    poly = PolyAngle((w, h), az, el, origin=tuple(origin), meta={"approximates": model.name})
    pr = rays_from_angles(*(M @ sol).T)  # poly.unproject(px), from the monomials at hand
    dang = ray_angle(pr, rays)
    # Pixel equivalent: angle error over the local angular size of a pixel (robust where the
    # model's own projection folds over outside its fitted domain).
    dpx = dang / pixel_angle
    err = {
        "order": order, "n_terms": nt, "n_samples": int(px.shape[0]),
        "max_px": float(np.nanmax(dpx)), "rms_px": float(np.sqrt(np.nanmean(dpx**2))),
        "max_mrad": float(dang.max() * 1e3), "rms_mrad": float(np.sqrt(np.mean(dang**2)) * 1e3),
    }
    if covered is not None and len(covered):
        from camchar.calib.diagnostics import observed_cells

        inside = observed_cells(px, np.asarray(covered, float), model.image_size) & np.isfinite(dpx)
        if inside.any():
            err["covered_max_px"] = float(dpx[inside].max())
            err["covered_rms_px"] = float(np.sqrt(np.mean(dpx[inside] ** 2)))
    return poly, err


def _header(title: str, cams: list[PolyAngle], approx: list[dict]) -> list[str]:
    ncoef = max(c.n_terms for c in cams)
    lines = [
        f"# Mfitvid image calibration written by camchar: {title}",
        f"# Written {_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')}; {len(cams)} camera(s), "
        f"image {cams[0].image_size[0]} x {cams[0].image_size[1]} px",
        "# Summary line: number of cameras, number of coefficients.",
        "# Origin line: origin_col origin_row for each camera (pixels).",
        "# Then one line per coefficient: per camera the inclination then the azimuth coefficient;",
        f"# terms u, v, u^2, uv, v^2, u^3, ... ({ncoef} written), a[0] = 0 not written.",
        "# u = col - origin_col (azimuth right), v = -(row - origin_row) (inclination up); radians.",
    ]
    for k, e in enumerate(approx):
        if e and e.get("n_samples"):
            lines.append(
                f"# camera {k + 1}: order-{e['order']} fit to {e['n_samples']} rays "
                f"of {e.get('source_model', 'the model')}: "
                f"max {e['max_px']:.3g} px / {e['max_mrad']:.3g} mrad, "
                f"RMS {e['rms_px']:.3g} px / {e['rms_mrad']:.3g} mrad"
                + (f"; over the covered image RMS {e['covered_rms_px']:.3g} px, max {e['covered_max_px']:.3g} px"
                   if "covered_rms_px" in e else "")
            )
    if len(lines) > HEADER_LINES:  # keep the study's 10-line header: merge the error lines
        extra = lines[HEADER_LINES - 1 :]
        lines = lines[: HEADER_LINES - 1] + ["# " + "; ".join(x.lstrip("# ") for x in extra)]
    while len(lines) < HEADER_LINES:
        lines.append("#")
    return lines


def imagecal_from_models(models, order: int = 3, title: str | None = None, step_px: float = 4.0,
                         covered: np.ndarray | None = None) -> ImagecalFile:
    """An :class:`ImagecalFile` for one or more camera models.

    Polynomial models are written as they are; any other central model is approximated by
    :func:`fit_polyangle` of ``order`` and the error recorded in the header and in
    ``approximation``.
    """
    if isinstance(models, CameraModel):
        models = [models]
    cams, approx = [], []
    for m in models:
        if isinstance(m, PolyAngle):
            cams.append(m)
            approx.append({})
        else:
            p, e = fit_polyangle(m, order=order, step_px=step_px, covered=covered)
            e["source_model"] = m.name
            cams.append(p)
            approx.append(e)
    title = title or ", ".join(sorted({m.name for m in models}))
    return ImagecalFile(cams, _header(title, cams, approx), [], {}, approx)

