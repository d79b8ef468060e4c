"""Calibration inputs: detections files, control-point CSV files and image folders to :class:`CalibData`.

Control-point CSV (points from another detector, hand measurements or a 3-D target)::

    # image_size: 768 576          (optional comment; otherwise pass image_size)
    view,point,x_m,y_m,z_m,col,row
    img0001,0,0.000,0.000,0.000,101.25,88.50
    ...

Every problem (a missing column, a non-numeric value, NaN) is reported with the file and line.

Examples
--------
>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "pts.csv"
>>> _ = p.write_text("view,point,x_m,y_m,z_m,col,row\\na,0,0,0,0,10,20\\na,1,0.1,0,0,nan,20\\n")
>>> try:
...     read_control_points(p, image_size=(64, 48))
... except Exception as e:
...     print(str(e).split("/")[-1])
pts.csv:3: col is not a finite number ('nan')
"""

from __future__ import annotations

import re

import numpy as np

from camchar.calib.bundle import CalibData
from camchar.errors import InputError

__all__ = ["read_control_points", "from_detections", "CSV_COLUMNS", "screen_views"]

CSV_COLUMNS = ("view", "point", "x_m", "y_m", "z_m", "col", "row")


#: Largest |x|, |y|, |z| of a control point (m): a target 1000 km across is a unit slip.
MAX_COORD_M = 1e6


def read_control_points(path, image_size=None) -> CalibData:
    """Read a control-point CSV file (see the module docstring).

    Parameters
    ----------
    path : str or Path
    image_size : (int, int), optional
        Needed when the file has no ``# image_size: W H`` comment.

    Raises
    ------
    InputError
        Naming the file and line: unreadable or binary file, a missing column, a value that is
        not a finite number, a coordinate beyond ``MAX_COORD_M``, a pixel outside the image.
    """
    from camchar.io.csvfile import parse_csv
    from camchar.io.numbers import check_image_size, parse_number
    from camchar.io.textfile import read_text

    text = read_text(path, "CSV")
    table = parse_csv(text, path, required=CSV_COLUMNS, allow_short=False)
    for c in table.comments:
        m = re.match(r"#\s*image_size\s*[:=]\s*([^\s,x]+)[\s,x]+([^\s,x]+)", c)
        if m and image_size is None:
            line = next(i for i, ln in enumerate(text.splitlines(), 1) if ln.strip() == c)
            image_size = (m.group(1), m.group(2))
            image_size = check_image_size([_whole(v, path, line) for v in image_size], path, line)
    if image_size is None:
        raise InputError("the image size is unknown: add a '# image_size: W H' line or pass --image-size", path)
    w, h = check_image_size(image_size, path)
    views, pids, obj, px = [], [], [], []
    for lineno, row in table.rows:
        if not row["view"]:
            raise InputError("empty view name", path, lineno)
        vals = {c: parse_number(row[c], c, path, lineno, limit=MAX_COORD_M) for c in ("x_m", "y_m", "z_m")}
        vals["col"] = parse_number(row["col"], "col", path, lineno, low=-0.5, high=w - 0.5)
        vals["row"] = parse_number(row["row"], "row", path, lineno, low=-0.5, high=h - 0.5)
        point = parse_number(row["point"], "point", path, lineno, low=0, limit=2.0 ** 31)
        if point != int(point):
            raise InputError(f"point must be an integer id ({row['point']!r})", path, lineno)
        views.append(row["view"])
        pids.append(int(point))
        obj.append([vals["x_m"], vals["y_m"], vals["z_m"]])
        px.append([vals["col"], vals["row"]])
    names = list(dict.fromkeys(views))
    index = {v: k for k, v in enumerate(names)}
    vidx = np.array([index[v] for v in views])
    obj = np.array(obj, float)
    planar = bool(np.all(np.abs(obj[:, 2]) < 1e-12))
    return CalibData((w, h), vidx, np.array(pids), obj, np.array(px, float), names,
                     planar, {"source": str(path)})


def _whole(text: str, path, line) -> int:
    from camchar.io.numbers import parse_int

    return parse_int(text, "image_size", path, line, low=1, high=100_000)


def from_detections(dets, source: str = "") -> tuple[CalibData, list[dict]]:
    """Usable views of a :class:`~camchar.detect.DetectionSet` as :class:`CalibData`.

    Returns the data and the views left out ``[{image, reason}]``. Views of another image size
    than the majority (rotated photos, another camera) are left out as ``wrong-size``; when no
    size has a majority it is an error naming the images.
    """
    rejected = []
    sizes = {}
    for v in dets.views:
        if v.usable and v.image_size:
            sizes.setdefault(tuple(v.image_size), []).append(v.image)
    odd = set()
    if len(sizes) > 1:
        counts = sorted(((len(n), s) for s, n in sizes.items()), reverse=True)
        txt = "; ".join(f"{s[0]}x{s[1]}: {', '.join(names[:3])}{' ...' if len(names) > 3 else ''}"
                        for s, names in sizes.items())
        if counts[0][0] == counts[1][0]:
            raise InputError(f"views have different image sizes and none is the majority ({txt}); calibrate one "
                             "camera and orientation at a time (remove or rotate the odd images)", source or None)
        major = counts[0][1]
        odd = {s for s in sizes if s != major}
    image_size = dets.image_size or (next(iter(sizes)) if sizes else None)
    if odd:
        image_size = major
    views, pids, obj, px, names = [], [], [], [], []
    for v in dets.views:
        if not v.usable:
            why = v.reason or v.status
            rejected.append({"image": v.image, "reason": f"wrong-size: {why}" if v.status == "wrong-size" else why})
            continue
        if v.image_size and tuple(v.image_size) in odd:
            rejected.append({"image": v.image, "reason": f"wrong-size: image is {v.image_size[0]}x{v.image_size[1]}, "
                             f"the majority of views are {major[0]}x{major[1]} (rotated photo or another camera?)"})
            continue
        k = len(names)
        names.append(v.image)
        views.append(np.full(v.n_points, k))
        pids.append(v.ids)
        obj.append(v.object_points)
        px.append(v.pixels)
    if image_size is None:
        raise InputError("no usable views (no board found in any image)", source or None)
    if not names:
        raise InputError("no usable views", source or None)
    data = CalibData(tuple(image_size), np.concatenate(views), np.concatenate(pids), np.concatenate(obj),
                     np.concatenate(px), names, bool(np.all(np.concatenate(obj)[:, 2] == 0)),
                     {"board": dets.board, "source": source})
    return data, rejected


def screen_views(data: CalibData, min_points: int = 6) -> tuple[CalibData, list[dict]]:
    """Drop views that cannot help: too few points, collinear points, duplicates of another view."""
    keep, rejected = [], []
    seen = []
    for v, m in data.views():
        name = data.view_names[v]
        n = int(m.sum())
        if n < min_points:
            rejected.append({"image": name, "reason": f"only {n} points (at least {min_points} needed)"})
            continue
        P = data.object_points[m]
        sv = np.linalg.svd(P - P.mean(axis=0), compute_uv=False)
        if sv[1] < 1e-6 * max(sv[0], 1e-12):
            rejected.append({"image": name, "reason": "points are collinear on the target"})
            continue
        px = data.pixels[m]
        key = (tuple(data.point[m]), px)
        dup = next((data.view_names[w] for w, (ids, q) in seen
                    if ids == key[0] and np.max(np.abs(q - px)) < 0.5), None)
        if dup is not None:
            rejected.append({"image": name, "reason": f"duplicate of {dup} (same points within 0.5 px)"})
            continue
        seen.append((v, key))
        keep.append(v)
    return data.subset_views(np.array(keep, dtype=int)), rejected
