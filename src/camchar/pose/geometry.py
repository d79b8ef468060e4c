"""Axes and attitude conventions of camchar.pose (target NED axes, camera body axes, 3-2-1 Euler).

Conventions
-----------
* **Target axes** (the marker geometry): NED-like, origin at the target's centre of gravity,
  ``x`` forward, ``y`` starboard, ``z`` down (metres).
* **Camera body axes**: with yaw = pitch = roll = 0 they are parallel to the target axes; the
  camera looks along body ``+x``; image right is body ``+y``; image down is body ``+z``.
  A marker direction ``b`` in body axes has

  - azimuth ``atan2(b_y, b_x)``, positive to starboard (image right),
  - inclination ``atan2(-b_z, hypot(b_x, b_y))``, positive up (against body ``+z``),

  the same angles the polynomial angle model gives for pixels (OpenCV camera frame
  ``(x right, y down, z forward) = (b_y, b_z, b_x)``).
* **Attitude**: aerospace yaw ``psi``, pitch ``theta``, roll ``phi`` applied in 3-2-1 order; the
  direction-cosine matrix from target to body axes is
  ``C = R1(phi) @ R2(theta) @ R3(psi)`` and ``b = C @ (m - X)`` for a marker ``m`` seen from a
  camera at ``X``.

Why the study started Mfitvid at roll = 3.14: in these conventions an upright camera behind
the aircraft has roll 0. Mfitvid's camera axes evidently had ``z`` pointing *up* (x forward,
y left, z up, the usual "FLU" frame of a ground-based videogrammetry system): that frame is
the FRD body frame turned by 180 degrees about ``x``, so an upright camera has roll = pi there.
camchar keeps one NED-consistent frame and offers the roll-pi start only as one start among
several (it converges to the upside-down mirror pose or back to roll 0).

References
----------
- Stevens, B. L. and Lewis, F. L. (2003). Aircraft Control and Simulation, 2nd ed., Wiley,
  section 1.3 (Euler angles, 3-2-1 direction-cosine matrix).
- Hobbs, S. E. (2003). Cranfield College of Aeronautics Report 208 (Mfitvid).

Examples
--------
>>> import numpy as np
>>> C = dcm_target_to_body(0.1, -0.2, 0.3)
>>> np.round(euler_from_dcm(C), 12).tolist()
[0.1, -0.2, 0.3]
>>> az, el = marker_angles(np.zeros(6), np.array([[10.0, 1.0, -1.0]]))[0]
>>> round(float(az), 6), round(float(el), 6)
(0.099669, 0.099177)
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "dcm_target_to_body", "euler_from_dcm", "marker_body", "marker_angles", "angles_from_body",
    "BODY_TO_OPENCV", "wrap_angle", "normalise_pose",
]

#: OpenCV camera frame from camera body axes: ``c = BODY_TO_OPENCV @ b``.
BODY_TO_OPENCV = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


def wrap_angle(a):
    """Angles wrapped to ``(-pi, pi]``."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2 * np.pi)


def dcm_target_to_body(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """``(3, 3)`` direction-cosine matrix from target to body axes (3-2-1 Euler)."""
    cps, sps = np.cos(yaw), np.sin(yaw)
    cth, sth = np.cos(pitch), np.sin(pitch)
    cph, sph = np.cos(roll), np.sin(roll)
    R3 = np.array([[cps, sps, 0.0], [-sps, cps, 0.0], [0.0, 0.0, 1.0]])
    R2 = np.array([[cth, 0.0, -sth], [0.0, 1.0, 0.0], [sth, 0.0, cth]])
    R1 = np.array([[1.0, 0.0, 0.0], [0.0, cph, sph], [0.0, -sph, cph]])
    return R1 @ R2 @ R3


def euler_from_dcm(C: np.ndarray) -> np.ndarray:
    """``(yaw, pitch, roll)`` of a target-to-body DCM; pitch in ``[-pi/2, pi/2]``."""
    pitch = -np.arcsin(np.clip(C[0, 2], -1.0, 1.0))
    yaw = np.arctan2(C[0, 1], C[0, 0])
    roll = np.arctan2(C[1, 2], C[2, 2])
    return np.array([yaw, pitch, roll])


def normalise_pose(p: np.ndarray) -> np.ndarray:
    """The same pose with its Euler angles in the canonical ranges."""
    q = np.array(p, dtype=float)
    q[3:] = euler_from_dcm(dcm_target_to_body(*q[3:]))
    return q


def marker_body(pose: np.ndarray, markers: np.ndarray) -> np.ndarray:
    """``(N, 3)`` marker directions (unnormalised) in camera body axes.

    Parameters
    ----------
    pose : (6,) array_like
        ``X, Y, Z`` (m, target axes), ``yaw, pitch, roll`` (rad).
    markers : (N, 3) array_like
        Marker positions in target axes (m).
    """
    pose = np.asarray(pose, dtype=float)
    C = dcm_target_to_body(*pose[3:])
    return (np.asarray(markers, dtype=float) - pose[:3]) @ C.T


def angles_from_body(b: np.ndarray) -> np.ndarray:
    """``(N, 2)`` azimuth, inclination (rad) of body-axes directions."""
    return np.stack([np.arctan2(b[:, 1], b[:, 0]), np.arctan2(-b[:, 2], np.hypot(b[:, 0], b[:, 1]))], axis=-1)


def marker_angles(pose: np.ndarray, markers: np.ndarray) -> np.ndarray:
    """``(N, 2)`` predicted azimuth and inclination of markers seen from ``pose``."""
    return angles_from_body(marker_body(pose, markers))
