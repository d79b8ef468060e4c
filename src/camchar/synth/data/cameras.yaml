# Camera presets for synthetic calibration images (camchar.synth.cameras.preset_camera).
#
# Provenance
# ----------
# eyecam: the "Yellow dot" Eyecam CMOS micro-camera of the 2008 Cranfield MSc study
#   (part ALM-2451G/4RX; datasheet: 3.66 mm board lens, "92 degree field angle", PAL stills
#   grabbed at 768 x 576). ASSUMPTION: the 92 degrees are the DIAGONAL field of view, as lens
#   makers usually quote it: the angle between the rays through the outer edges of the two
#   opposite corner pixels. The distortion coefficients are NOT measured; they are chosen
#   here to give strong barrel distortion (about 24 % radial compression at the image corner)
#   whose radial mapping r_d(r) = r (1 + k1 r^2 + k2 r^4) is strictly increasing for every
#   r >= 0 (its derivative 1 + 3 k1 r^2 + 5 k2 r^4 has its minimum 0.49 at r^2 = 1.07), so
#   the model is invertible over the whole image and beyond. The focal length in pixels is
#   not stored: it is solved so that the diagonal field of view is exactly
#   diagonal_fov_deg (about 610 px, i.e. a 6.0 um pixel pitch for the 3.66 mm lens - about
#   right for a 1/3-inch PAL sensor).
# webcam: a generic 640 x 480 webcam with mild barrel distortion (illustrative values).
# wide: a generic 1024 x 768 wide-angle camera (OpenCV rational model, 125 degrees
#   diagonal), illustrative values: r_d = r (1 + k1 r^2) / (1 + k4 r^2) has derivative
#   numerator 1 + (3 k1 - k4) r^2 + k1 k4 r^4 > 0 for all r, so it is monotonic everywhere.
#
# Fields: model (camchar.calib lens model name), image_size [width, height],
# diagonal_fov_deg (solve fx = fy for it) or fx / fy, and the distortion parameters.
# The principal point is the image centre ((w - 1) / 2, (h - 1) / 2) unless cx / cy given.

eyecam:
  description: "Eyecam micro-camera (Yellow dot), 3.66 mm lens, 92 deg diagonal field angle, PAL 768x576"
  model: pinhole-brown
  image_size: [768, 576]
  focal_length_mm: 3.66
  diagonal_fov_deg: 92.0
  k1: -0.32
  k2: 0.09

webcam:
  description: "ordinary 640x480 webcam, mild barrel distortion"
  model: pinhole-brown
  image_size: [640, 480]
  fx: 600.0
  fy: 600.0
  k1: -0.06
  k2: 0.02

wide:
  description: "1024x768 wide-angle camera, OpenCV rational distortion, about 125 deg diagonal"
  model: opencv-rational
  image_size: [1024, 768]
  diagonal_fov_deg: 125.0
  k1: 0.02
  k4: 0.12
