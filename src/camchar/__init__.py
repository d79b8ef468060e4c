"""camchar: camera calibration and characterisation for machine-vision navigation.

Subpackages
-----------
calib       camera models, calibration fits, Mfitvid/OpenCV/mrcal/ROS file formats
detect      calibration-target detection (chessboard, ChArUco, dot grids)
synth       synthetic images with known ground truth (calibration targets, LED scenes)
colour      RGB/LED sensitivity analysis (the study's Experiment 2)
atmosphere  Elterman (1968) attenuation and LED visibility
pose        camera pose from LED markers (the Mfitvid job)
reports     PDF characterisation report
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
