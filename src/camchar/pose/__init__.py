"""Camera pose from LED markers through a calibration (the Mfitvid job, in one step).

SYNOPSIS
--------
>>> from camchar.pose import fit_pose, load_study_experiment3
>>> study = load_study_experiment3()
>>> obs = study.observations["17jul-0009"]
>>> res = fit_pose(study.model, obs.xyz, obs.pixels, start_xyz=study.truth["17jul-0009"])
>>> [round(float(v), 2) for v in res.params[:3]], study.truth["17jul-0009"].tolist()
([-5.28, 0.33, -0.12], [-5.86, 0.0, -0.4])

References
----------
- Hobbs, S. E. (2003). Target position and trajectory measurements by videogrammetry.
  Cranfield College of Aeronautics Report 208 (AVI1, Mfitvid).
"""

from camchar.pose.fit import PARAM_NAMES, PoseResult, fit_pose, observed_angles, pose_starts, synthetic_pixels
from camchar.pose.geometry import dcm_target_to_body, euler_from_dcm, marker_angles
from camchar.pose.observations import (
    Observation, load_markers, load_pixels, load_truth, observation_from_avi1, load_study_experiment3,
)

__all__ = [
    "PARAM_NAMES", "PoseResult", "fit_pose", "observed_angles", "pose_starts", "synthetic_pixels",
    "dcm_target_to_body", "euler_from_dcm", "marker_angles",
    "Observation", "load_markers", "load_pixels", "load_truth", "observation_from_avi1", "load_study_experiment3",
]
