# title: Camera presets for the marker-visibility model
# fields: ifov_rad (angle per pixel), focal_length_mm, f_number, optics_transmission, qe ([[nm, quantum efficiency], ...] linear interpolation, zero outside), read_noise_e, dark_current_e_s, full_well_e, exposure_s [min, max], auto_exposure_target (fraction of full well the background is driven to), spot_fraction (fraction of a point image's energy in its brightest pixel)
# source_eyecam: the Eyecam ALM-2451G/4RX specs as quoted in the Cranfield University MSc thesis (2008, College of Aeronautics): PAL, 365 k pixels, 380 TV lines, auto exposure 1/60-1/15000 s, min illumination < 3 lux at f/1.2, SNR > 48 dB, 3.66 mm lens, 92 deg field; ifov measured 2.2-2.3 mrad per still pixel (imagecal, Experiment 1)
# assumed_eyecam: f/1.2 (the only aperture the spec names; board lenses are often f/2.0: signal and background both x0.36), optics transmission 0.85, full well 20000 e- (typical 2008 CMOS with ~8 um pixels), read noise = full well / 10^(48/20) = 80 e- (from SNR > 48 dB, including the analogue video link), dark current 200 e-/s, QE: colour CMOS mean of the Bayer channels with IR-cut filter (peak 0.28), spot fraction 0.25 (380 TV lines over 768 still pixels blurs a point over ~1.5 px each way; MPEG-2 softens it further)
# source_mv: TYPICAL Sony Pregius IMX252-class monochrome global-shutter camera (3.45 um pixels, QE ~0.65 peak, 2.5 e- read noise, 10.5 ke- full well) with a 12 mm f/2.0 lens; typical datasheet values of the class, not a particular model
cameras:
  eyecam:
    description: Eyecam ALM-2451G/4RX colour CMOS micro-camera (the study's Yellow dot unit)
    ifov_rad: 0.00225
    focal_length_mm: 3.66
    f_number: 1.2
    optics_transmission: 0.85
    qe: [[380, 0.0], [400, 0.08], [450, 0.22], [500, 0.26], [550, 0.28], [600, 0.25], [650, 0.17], [680, 0.08], [700, 0.04], [750, 0.01], [800, 0.0]]
    read_noise_e: 80
    dark_current_e_s: 200
    full_well_e: 20000
    exposure_s: [6.667e-05, 0.016667]
    auto_exposure_target: 0.45
    spot_fraction: 0.25
  machine-vision:
    description: IMX252-class monochrome global-shutter camera, 3.45 um pixels, 12 mm f/2.0 lens
    ifov_rad: 0.0002875
    focal_length_mm: 12.0
    f_number: 2.0
    optics_transmission: 0.9
    qe: [[350, 0.0], [400, 0.45], [450, 0.62], [500, 0.66], [550, 0.64], [600, 0.58], [650, 0.5], [700, 0.42], [750, 0.33], [800, 0.25], [850, 0.18], [900, 0.12], [950, 0.07], [1000, 0.03], [1050, 0.0]]
    read_noise_e: 2.5
    dark_current_e_s: 5
    full_well_e: 10500
    exposure_s: [1.0e-05, 1.0]
    auto_exposure_target: 0.45
    spot_fraction: 0.5
