"""Camera models, calibration fits and calibration file formats.

Every lens model implements :class:`~camchar.calib.model.CameraModel`
(``project`` / ``unproject`` / ``project_jacobian`` / ``to_dict`` / ``from_dict``) and is
registered in :data:`~camchar.calib.model.MODELS` by name.
"""

from camchar.calib.model import MODELS, CameraModel, model_from_dict, register_model
from camchar.calib.pinhole import OpenCVRational, PinholeBrown
from camchar.calib.polyangle import PolyAngle
from camchar.calib.fisheye import OpenCVFisheye  # noqa: E402 - registers "opencv-fisheye"
from camchar.calib.mrcal_model import MrcalModel  # noqa: E402 - registers "mrcal" (mrcal imported lazily)

__all__ = ["MODELS", "CameraModel", "model_from_dict", "register_model", "PinholeBrown", "OpenCVRational", "PolyAngle",
           "OpenCVFisheye", "MrcalModel"]
