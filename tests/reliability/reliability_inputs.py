"""Valid input files of every kind camchar reads, written into a folder, for the bad-input tests.

Each writer makes one small, valid file; the catalogue and the fuzzers then break copies of it.
Truth for the synthetic files comes from a known camera (``PinholeBrown`` with the eyecam's
focal length) projecting a known board, so the valid files load without error.
"""

from __future__ import annotations

import json
import struct
import zlib
from importlib.resources import files
from pathlib import Path

import cv2
import numpy as np

from camchar.calib import PinholeBrown

CAMERA = PinholeBrown((768, 576), fx=400.0, fy=401.0, cx=383.0, cy=288.0, k1=-0.3, k2=0.1)


def pose_data(name: str) -> str:
    return (files("camchar.pose") / "data" / name).read_text()


def board_views(n_views: int = 4, cols: int = 9, rows: int = 6, spacing: float = 0.026):
    """``[(ids, pixels, object_points)]`` of a board seen by :data:`CAMERA` from ``n_views`` poses."""
    j, i = np.meshgrid(np.arange(cols), np.arange(rows))
    obj = np.column_stack([j.ravel() * spacing, i.ravel() * spacing, np.zeros(cols * rows)])
    out = []
    for k in range(n_views):
        rvec = np.array([0.2 * np.sin(k), 0.25 * np.cos(k), 0.05 * k])
        tvec = np.array([-0.1, -0.07, 0.45 + 0.03 * k])
        R, _ = cv2.Rodrigues(rvec)
        cam = obj @ R.T + tvec
        K = np.array([[400.0, 0, 383.0], [0, 401.0, 288.0], [0, 0, 1]])
        px, _ = cv2.projectPoints(cam, np.zeros(3), np.zeros(3), K, np.array([-0.3, 0.1, 0, 0, 0.0]))
        out.append((np.arange(cols * rows), px.reshape(-1, 2), obj))
    return out


def detections_dict(n_views: int = 4) -> dict:
    views = [{"image": f"v{k}.png", "status": "found", "reason": "", "image_size": [768, 576],
              "ids": ids.tolist(), "pixels": px.tolist(), "object_points": obj.tolist()}
             for k, (ids, px, obj) in enumerate(board_views(n_views))]
    return {"schema": "camchar.detections/1",
            "board": {"pattern": "chessboard", "cols": 9, "rows": 6, "spacing_m": 0.026},
            "image_size": [768, 576], "created": "2026-01-01T00:00:00Z", "meta": {}, "views": views}


def control_points_csv(n_views: int = 4) -> str:
    lines = ["# image_size: 768 576", "view,point,x_m,y_m,z_m,col,row"]
    for k, (ids, px, obj) in enumerate(board_views(n_views)):
        for i, p, o in zip(ids, px, obj):
            lines.append(f"v{k},{i},{o[0]:.4f},{o[1]:.4f},{o[2]:.4f},{p[0]:.3f},{p[1]:.3f}")
    return "\n".join(lines) + "\n"


def chessboard_image(cols: int = 9, rows: int = 6, square_px: int = 22, margin_px: int = 30) -> np.ndarray:
    """A grey image of a chessboard with ``cols x rows`` inner corners (blurred a little)."""
    w, h = (cols + 1) * square_px + 2 * margin_px, (rows + 1) * square_px + 2 * margin_px
    img = np.full((h, w), 230, np.uint8)
    for r in range(rows + 1):
        for c in range(cols + 1):
            if (r + c) % 2 == 0:
                y, x = margin_px + r * square_px, margin_px + c * square_px
                img[y:y + square_px, x:x + square_px] = 25
    return cv2.GaussianBlur(img, (0, 0), 0.8)


def png_header_only(width: int, height: int, idat: bytes = b"") -> bytes:
    """A PNG whose header declares ``width x height`` (8-bit grey) with little or no pixel data."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat or zlib.compress(b"\0" * 64))
            + chunk(b"IEND", b""))


def valid_paths(d: Path) -> dict[str, Path]:
    """``{kind: path}`` of the valid files :func:`write_valid_inputs` writes into ``d``."""
    names = {"imagecal": "cam.imagecal.txt", "avi1": "pos0000.txt", "opencv": "cam.opencv.yaml",
             "ros": "cam.ros.yaml", "mrcal": "cam.cameramodel", "json": "cam.json", "detections": "det.json",
             "points": "points.csv", "table": "table.csv", "markers": "markers.csv", "pixels": "pixels.csv",
             "truth": "truth.csv", "manifest": "manifest.csv", "image": "board.png"}
    return {k: Path(d) / v for k, v in names.items()}


def write_valid_inputs(d: Path) -> dict[str, Path]:
    """Write one valid file of each kind into ``d``; return ``{kind: path}``."""
    from camchar.calib.formats import write_model
    from camchar.colour.tables import load_study_table, write_table_csv

    d.mkdir(parents=True, exist_ok=True)
    p = valid_paths(d)
    p["imagecal"].write_text(pose_data("yellow_dot_first_order.imagecal.txt"))
    p["avi1"].write_text(pose_data("avi1_17jul_0000.txt"))
    for fmt in ("opencv", "ros", "mrcal", "json"):
        write_model(p[fmt], CAMERA, fmt)
    p["detections"].write_text(json.dumps(detections_dict()))
    p["points"].write_text(control_points_csv())
    write_table_csv(p["table"], [r for r in load_study_table() if not r.is_aggregate])
    p["markers"].write_text(pose_data("piper_cub_leds.csv"))
    p["pixels"].write_text(pose_data("experiment3_pixels.csv"))
    p["truth"].write_text(pose_data("experiment3_truth.csv"))
    cv2.imwrite(str(p["image"]), chessboard_image())
    img = np.full((60, 80, 3), 20, np.uint8)
    img[20:30, 30:40] = (40, 40, 240)
    cv2.imwrite(str(d / "led0.png"), img)
    p["manifest"].write_text("image,camera,distance_m,lighting,label,x,y,w,h\nled0.png,cam,0.5,dark,top,30,20,10,10\n")
    return p
