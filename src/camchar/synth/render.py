"""Ray-traced rendering of a planar calibration board through any camchar camera model.

For every pixel, a regular ``n x n`` grid of sample points (``supersample``) is unprojected
through the camera model once per camera; each pose then only intersects those rays with
the board plane, shades the pattern analytically (:mod:`camchar.synth.patterns`) and
averages the samples (box-filter antialiasing). Sensor effects follow: vignetting,
defocus blur (applied to the supersamples, before pixel integration, as optics do),
Gaussian sensor noise, 8-bit quantisation, optional PAL interlace and JPEG. Samples whose
ray the camera does not define (outside a circular fisheye's image circle) receive no light
(0 DN before noise). Rays more than 90 degrees from the optical axis are traced like any
other (a board beside or slightly behind the camera is seen by a fisheye of over 180 degrees).

Pixel convention: the centre of pixel ``(col, row)`` is at image coordinate ``(col, row)``
(the top-left pixel spans -0.5..0.5), the convention of :mod:`camchar.calib` and of OpenCV's
corner output, so ground truth from ``camera.project`` needs no offset.

References
----------
- Pharr, M., Jakob, W. and Humphreys, G. (2016). Physically Based Rendering, 3rd ed.,
  ch. 7 (sampling and reconstruction: supersampling with a box filter).
- Horn, B. K. P. (1986). Robot Vision, sec. 10.5: cos^4 off-axis fall-off of irradiance.

Examples
--------
>>> from camchar.calib import PinholeBrown
>>> from camchar.targets import Board
>>> from camchar.synth.poses import Pose
>>> cam = PinholeBrown((64, 48), fx=60.0, fy=60.0, cx=31.5, cy=23.5)
>>> r = Renderer(cam, supersample=2)
>>> img = r.render(Board("chessboard", 3, 2, 0.01), Pose(np.zeros(3), np.array([-0.01, -0.005, 0.1])),
...                RenderSettings(noise_dn=0.0, blur_px=0.0, vignetting=0.0))
>>> img.shape, img.dtype.name
((48, 64), 'uint8')
>>> int(img[19, 24]), int(img[19, 27])  # feature 0 is at (25.5, 20.5): up-left black, up-right white
(30, 220)
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass

import cv2
import numpy as np

from camchar.calib import CameraModel
from camchar.errors import InputError
from camchar.synth.patterns import shade
from camchar.synth.poses import Pose
from camchar.targets import Board

__all__ = ["RenderSettings", "Renderer", "apply_sensor", "sample_positions", "INTERLACE_MODES"]


@dataclass
class RenderSettings:
    """Image-formation settings (digital numbers, DN, on a 0-255 scale).

    Attributes
    ----------
    black_dn, white_dn : float
        Levels of black ink and white paper at the image centre.
    background_dn : float
        Level of the scene behind the board.
    blur_px : float
        Gaussian defocus blur sigma in pixels (0 = none).
    noise_dn : float
        Gaussian sensor-noise sigma in DN.
    vignetting : float
        Fraction of cos^4 fall-off applied: gain = 1 - v (1 - cos^4 theta).
    jpeg_quality : int or None
        Pass the image through JPEG at this quality (None = lossless).
    interlace : str or None
        None, ``"fields"`` (odd field shifted by ``interlace_shift_px``, as two PAL fields
        20 ms apart with the camera moving) or ``"blend"`` (the same, then the rows
        averaged with their neighbours as a simple deinterlacer does).
    interlace_shift_px : float
        Horizontal offset of the odd field in pixels (positive: scene moves right).
    rgb : bool
        Three-channel output (BGR order, as OpenCV writes it) with a slight colour cast.
    """

    black_dn: float = 30.0
    white_dn: float = 220.0
    background_dn: float = 110.0
    blur_px: float = 0.6
    noise_dn: float = 2.0
    vignetting: float = 0.5
    jpeg_quality: int | None = None
    interlace: str | None = None
    interlace_shift_px: float = 0.5
    rgb: bool = False

    def to_dict(self) -> dict:
        return asdict(self)

    def __post_init__(self):
        if self.interlace is not None and self.interlace not in INTERLACE_MODES:
            raise InputError(f"unknown interlace mode {self.interlace!r}; use {', '.join(INTERLACE_MODES)}")
        if self.jpeg_quality is not None and not 1 <= int(self.jpeg_quality) <= 100:
            raise InputError(f"JPEG quality must be 1-100, got {self.jpeg_quality}")
        if self.blur_px < 0 or self.noise_dn < 0:
            raise InputError("blur and noise must not be negative")


def _sample_offsets(shape: tuple[int, int], n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Stratified jitter: each sample lies at a random point of its 1/n x 1/n cell.

    A regular sample grid quantises a near-horizontal edge to steps of 1/n pixel all along
    it, which biases corner positions by several hundredths of a pixel; jittering the
    samples turns that aliasing into fine noise that a corner or dot detector averages out.
    """
    rng = np.random.default_rng(seed)
    return ((rng.random(shape, dtype=np.float32) - np.float32(0.5)) / np.float32(n),
            (rng.random(shape, dtype=np.float32) - np.float32(0.5)) / np.float32(n))


def sample_positions(camera: CameraModel, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``(H*n, W*n)`` column and row coordinates of the supersamples (float64)."""
    w, h = camera.image_size
    off = (np.arange(n) + 0.5) / n - 0.5
    cols = (np.arange(w)[:, None] + off[None, :]).ravel()
    rows = (np.arange(h)[:, None] + off[None, :]).ravel()
    du, dv = _sample_offsets((h * n, w * n), n, seed)
    return cols[None, :] + du, rows[:, None] + dv


@functools.lru_cache(maxsize=4)
def _sample_rays(camera: CameraModel, n: int, seed: int = 0, knot_step_px: float = 2.0) -> np.ndarray:
    """``(H*n, W*n, 3)`` float32 unit rays of the jittered supersamples (NaN where undefined).

    Unprojecting millions of samples one by one is slow for models without a closed-form
    inverse, so the rays are unprojected exactly on a knot grid every ``knot_step_px``
    pixels, interpolated with bicubic splines on the (tensor) grid of stratum centres, and
    moved to the jittered sample by a first-order Taylor step; the error is far below
    1e-3 px (tested).
    """
    from scipy.interpolate import RectBivariateSpline

    w, h = camera.image_size
    off = (np.arange(n) + 0.5) / n - 0.5
    cols = (np.arange(w)[:, None] + off[None, :]).ravel()
    rows = (np.arange(h)[:, None] + off[None, :]).ravel()
    du, dv = _sample_offsets((h * n, w * n), n, seed)
    kc = np.arange(-1.0 - knot_step_px, w + knot_step_px + 1e-9, knot_step_px)
    kr = np.arange(-1.0 - knot_step_px, h + knot_step_px + 1e-9, knot_step_px)
    kcc, krr = np.meshgrid(kc, kr)
    krays = camera.unproject(np.stack([kcc, krr], axis=-1))
    rays = np.empty((h * n, w * n, 3), dtype=np.float32)
    if not np.all(np.isfinite(krays)):
        # some rays undefined (e.g. outside a fisheye circle): exact unprojection instead
        for r0 in range(0, h * n, 128):
            cc = cols[None, :] + du[r0:r0 + 128]
            rr = rows[r0:r0 + 128, None] + dv[r0:r0 + 128]
            rays[r0:r0 + 128] = camera.unproject(np.stack([cc, rr], axis=-1))
        return rays
    for k in range(3):
        spl = RectBivariateSpline(kr, kc, krays[..., k], kx=3, ky=3)
        rays[..., k] = (spl(rows, cols, grid=True) + spl(rows, cols, dy=1, grid=True) * du
                        + spl(rows, cols, dx=1, grid=True) * dv)
    rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
    return rays


@functools.lru_cache(maxsize=4)
def _cos4(camera: CameraModel) -> np.ndarray:
    w, h = camera.image_size
    cc, rr = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    rays = camera.unproject(np.stack([cc, rr], axis=-1))
    cz = np.clip(np.nan_to_num(rays[..., 2], nan=0.0), 0.0, 1.0)  # no light beyond 90 degrees
    return (cz**4).astype(np.float32)


class Renderer:
    """Renders boards through one camera; the sample rays are computed once and reused.

    Parameters
    ----------
    camera : CameraModel
    supersample : int
        Samples per pixel along each axis (3 -> 9 samples per pixel).
    """

    def __init__(self, camera: CameraModel, supersample: int = 3):
        if supersample < 1:
            raise InputError(f"supersample must be >= 1, got {supersample}")
        self.camera = camera
        self.n = int(supersample)
        self.rays = _sample_rays(camera, self.n)
        w, h = camera.image_size
        dark = ~np.isfinite(self.rays[..., 2])
        #: ``(H, n, W, n)`` samples outside the camera's field (None when there are none)
        self.dark = dark.reshape(h, self.n, w, self.n) if dark.any() else None

    def board_coordinates(self, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        """Board-plane ``(x, y)`` hit by every sample ray; NaN where the ray misses.

        Returns
        -------
        x, y : (H*n, W*n) float32 ndarrays (metres)
        """
        R = pose.rotation_matrix.astype(np.float32)
        t = np.asarray(pose.tvec, dtype=np.float32)
        # Ray point s*d hits the plane n.(X - t) = 0 at s = n.t / n.d; board coordinates
        # are then (R^T (s d - t))_xy = s (d.R[:,0], d.R[:,1]) - (R^T t)_xy.
        proj = self.rays @ R  # (..., 3): d . R[:, k]
        nt = float(R[:, 2] @ t)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = nt / proj[..., 2]
            rt = R.T @ t
            x = s * proj[..., 0] - rt[0]
            y = s * proj[..., 1] - rt[1]
        miss = ~(s > 0)
        x[miss] = np.nan
        y[miss] = np.nan
        return x, y

    def reflectance(self, board: Board, pose: Pose) -> np.ndarray:
        """``(H, n, W, n)`` float32 reflectance of every sample; NaN off the board sheet."""
        x, y = self.board_coordinates(pose)
        refl = shade(board, x, y)
        w, h = self.camera.image_size
        return refl.reshape(h, self.n, w, self.n)

    def render(self, board: Board, pose: Pose, settings: RenderSettings | None = None,
               rng: np.random.Generator | None = None) -> np.ndarray:
        """Render one view to an 8-bit image.

        Parameters
        ----------
        board : Board
        pose : Pose
        settings : RenderSettings, optional
        rng : numpy Generator, optional
            Noise source (default: seeded with 0, so a render is repeatable).

        Returns
        -------
        image : (H, W) or (H, W, 3) uint8 ndarray
        """
        st = settings or RenderSettings()
        samples = self.reflectance(board, pose)
        bg = np.float32((st.background_dn - st.black_dn) / (st.white_dn - st.black_dn))
        samples = np.where(np.isnan(samples), bg, samples)
        if self.dark is not None:  # no light outside the image circle: 0 DN
            samples = np.where(self.dark, np.float32(-st.black_dn / (st.white_dn - st.black_dn)), samples)
        if st.blur_px > 0:
            # Optical blur acts before the pixels integrate the light: blurring after
            # sampling would leave the aliasing of sharp edges (pixel-locking of corners).
            w, h = self.camera.image_size
            flat = samples.reshape(h * self.n, w * self.n)
            flat = cv2.GaussianBlur(flat, (0, 0), st.blur_px * self.n, borderType=cv2.BORDER_REFLECT)
            samples = flat.reshape(samples.shape)
        refl = samples.mean(axis=(1, 3), dtype=np.float32)
        dn = np.float32(st.black_dn) + np.float32(st.white_dn - st.black_dn) * refl
        if st.interlace:
            # the odd field sees the same scene shifted by the motion between the fields
            shifted = cv2.warpAffine(dn, np.float32([[1, 0, st.interlace_shift_px], [0, 1, 0]]),
                                     (dn.shape[1], dn.shape[0]), flags=cv2.INTER_LINEAR,
                                     borderMode=cv2.BORDER_REPLICATE)
            dn[1::2] = shifted[1::2]
        return apply_sensor(dn, self.camera, st, rng)


INTERLACE_MODES = ("fields", "blend")


def apply_sensor(dn: np.ndarray, camera: CameraModel, settings: RenderSettings,
                 rng: np.random.Generator | None = None) -> np.ndarray:
    """Vignetting, noise, quantisation and JPEG applied to a float DN image.

    (Defocus blur is applied by :meth:`Renderer.render` before pixel integration.)

    Parameters
    ----------
    dn : (H, W) float ndarray
        Scene irradiance in DN.
    camera : CameraModel
        For the off-axis angle of each pixel (vignetting).
    settings : RenderSettings
    rng : numpy Generator, optional

    Returns
    -------
    image : (H, W) or (H, W, 3) uint8 ndarray

    References
    ----------
    - Horn, B. K. P. (1986). Robot Vision, sec. 10.5 (cos^4 law).
    """
    st = settings
    rng = rng or np.random.default_rng(0)
    img = dn.astype(np.float32)
    if st.vignetting > 0:
        img = img * (1 - st.vignetting * (1 - _cos4(camera)))
    if st.interlace == "blend":
        img = cv2.filter2D(img, -1, np.float32([[0.25], [0.5], [0.25]]), borderType=cv2.BORDER_REFLECT)
    if st.rgb:
        img = np.stack([img * 0.92, img, img * 0.97], axis=-1)  # BGR: slight warm cast
    if st.noise_dn > 0:
        img = img + rng.normal(0.0, st.noise_dn, img.shape).astype(np.float32)
    out = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    if st.jpeg_quality is not None:
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(st.jpeg_quality)])
        out = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    return out
