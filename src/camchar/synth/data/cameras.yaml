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

# --- lenses outside the Brown / rational pinhole family (camchar.synth.lenses.RadialLens) ----
# model: radial-lens, projection: a key of camchar.synth.lenses.PROJECTIONS (perspective,
# stereographic, equidistant, equisolid, orthographic, kannala-brandt) with its coefficients
# k1..k4 (kannala-brandt only). The focal length fx = fy is solved in closed form from
# diagonal_fov_deg (half the field at the corner pixel's outer edge: f = half diagonal (px) /
# g(fov / 2)), or from image_circle_diameter_px and field_deg (f = circle radius / g(field / 2)).
# field_deg: the lens's full field (the image circle); rays beyond it are not imaged.
# pose_aim: line-of-sight makes camchar.synth.poses tilt each board about the line of sight
# to it (not about the optical axis), so boards far off the axis face the camera.
#
# Provenance: illustrative lenses of the kinds in Kannala and Brandt (2006), IEEE TPAMI 28(8),
# 1335-1340 (equidistant, stereographic, equisolid and their generic polynomial); none is a
# measured lens.
# fisheye150: Kannala-Brandt theta_d = theta (1 + k1 theta^2 + k2 theta^4), k1 = -0.04,
#   k2 = 0.004: about 6 % radial compression against equidistant at 75 deg; slope
#   1 + 3 k1 t^2 + 5 k2 t^4 has its minimum 0.82 at t^2 = 3, so it is monotonic to 180 deg.
#   OpenCV's fisheye model represents it exactly; the pinhole models cannot (corners at 75 deg).
# fisheye185: equidistant, 185 deg image circle 740 px across inside a 1024 x 768 frame (a
#   circular fisheye: the frame corners are dark); rays up to 92.5 deg from the axis.
# stereographic: r = 2 f tan(theta / 2), 160 deg diagonal on 800 x 600.
# eyecam-fisheye: the Eyecam's sensor and 92 deg diagonal field (see eyecam) with an equisolid
#   lens r = 2 f sin(theta / 2) instead of Brown distortion (f about 614 px, 6.0 um pitch for
#   3.66 mm): same field, a profile neither Heikkila's nor OpenCV's pinhole model holds exactly.

fisheye150:
  description: "1000x750 Kannala-Brandt fisheye, 150 deg diagonal"
  model: radial-lens
  projection: kannala-brandt
  image_size: [1000, 750]
  diagonal_fov_deg: 150.0
  k1: -0.04
  k2: 0.004
  pose_aim: line-of-sight

fisheye185:
  description: "1024x768 circular equidistant fisheye, 185 deg image circle 740 px across"
  model: radial-lens
  projection: equidistant
  image_size: [1024, 768]
  field_deg: 185.0
  image_circle_diameter_px: 740.0
  pose_aim: line-of-sight

stereographic:
  description: "800x600 stereographic lens r = 2 f tan(theta/2), 160 deg diagonal"
  model: radial-lens
  projection: stereographic
  image_size: [800, 600]
  diagonal_fov_deg: 160.0
  pose_aim: line-of-sight

eyecam-fisheye:
  description: "Eyecam sensor (768x576, 3.66 mm) with an equisolid lens, 92 deg diagonal"
  model: radial-lens
  projection: equisolid
  image_size: [768, 576]
  focal_length_mm: 3.66
  diagonal_fov_deg: 92.0
