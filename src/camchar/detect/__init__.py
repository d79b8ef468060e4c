"""Calibration-target detection: chessboard, ChArUco, symmetric and asymmetric dot grids."""

from camchar.detect.result import Detection, DetectionSet, load_detections, save_detections

__all__ = ["Detection", "DetectionSet", "load_detections", "save_detections"]
