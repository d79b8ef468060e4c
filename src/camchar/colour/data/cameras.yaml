# Camera colour presets for the synthetic LED scene generator (camchar.synth.led_scene).
# Provenance: NOT measured spectral data. Hand-tuned models chosen so that rendered
# Experiment-2 images reproduce the findings of the 2008 Cranfield MSc thesis:
#  - eyecam: the ALM-2451G/4RX CMOS micro-camera (768 x 576 PAL stills, 92 deg field,
#    automatic exposure 1/60-1/15000 s plus gain). Strong channel crosstalk and analogue
#    video levels (white at about 235, soft knee) record the red LED as near-white
#    (study: R 228.8, G 222.5, B 219.4 on average), noisy.
#  - consumer: an Olympus C-180-like digital camera: clean red LED
#    (study: R ~ 248, G ~ 126, B ~ 151 on average; B > G is modelled as a weak
#    red lobe of the blue filter).
# Sensitivities are sums of Gaussian lobes [peak_nm, sigma_nm, weight] per channel; crosstalk
# is a 3x3 matrix (output channel rows, input channel columns) applied to linear signals;
# video_noise_dn is noise added after clipping (analogue link / compression), in output levels.
eyecam:
  description: small-sensor CMOS micro-camera over an analogue video link (auto exposure saturates the LED)
  image_size: [768, 576]
  focal_px: 371.0
  psf_sigma_px: 1.1
  halo_fraction: 0.01
  halo_sigma_px: 6.0
  sensitivities:
    R: [[605, 40, 1.0]]
    G: [[540, 45, 1.0]]
    B: [[460, 35, 1.0]]
  crosstalk: [[1.0, 0.15, 0.05], [0.30, 1.0, 0.15], [0.25, 0.15, 1.0]]
  white_balance: auto
  exposure: {mode: auto, target: 0.18, min: 0.02, max: 8.0, shutter_max: 1.0}
  knee: 0.70
  white_level: 236
  black_level: 16
  noise: {read: 0.006, shot: 0.0015, gain_exponent: 0.5}
  video_noise_dn: 2.0
consumer:
  description: consumer digital camera (Olympus C-180-like), clean colour
  image_size: [800, 600]
  focal_px: 600.0
  psf_sigma_px: 0.8
  halo_fraction: 0.005
  halo_sigma_px: 4.0
  sensitivities:
    R: [[600, 30, 1.0]]
    G: [[535, 27, 1.0]]
    B: [[455, 28, 1.0], [690, 20, 0.0004]]
  crosstalk: [[1.0, 0.02, 0.0], [0.0, 1.0, 0.02], [0.0, 0.02, 1.0]]
  white_balance: auto
  exposure: {mode: auto, target: 0.18, min: 0.05, max: 0.8, shutter_max: 0.8}
  knee: 0.90
  white_level: 250
  black_level: 0
  noise: {read: 0.002, shot: 0.0004, gain_exponent: 0.5}
  video_noise_dn: 0.5
