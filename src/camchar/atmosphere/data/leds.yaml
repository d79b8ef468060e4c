# title: LED sources for marker-visibility calculations
# source_kingbright: Kingbright L-53SRC-* (GaAlAs super bright red, water clear, 5 mm) and L-53SGC (GaP green) datasheets, as quoted in the Cranfield University MSc thesis (2008, College of Aeronautics)
# source_high_power: DATASHEET-TYPICAL values for common 1 W-class emitters (Lumileds LUXEON Rebel colour line, Cree XP-E colour line, OSRAM OSLON / SFH 4715 infrared); these are TYPICAL values of the class at the stated test current, not a particular part's guaranteed figures
# fields: peak_nm, fwhm_nm (spectral half-width, full width at half maximum), half_angle_deg (angle where intensity falls to half), vf_V and if_A (forward voltage and current at test), and EITHER luminous_intensity_cd [min, max] (datasheet bin) OR wall_plug_efficiency (radiant flux / electrical power) for emitters specified by flux
# assumed: L-53SGC half-angle, peak, FWHM and forward voltage are not in the study: GaP green typicals (568 nm, 30 nm, 2.2 V at 20 mA) and the same 30 degree package as the L-53SRC are ASSUMED
leds:
  L-53SRC-A:  {family: Kingbright L-53SRC, colour: red, peak_nm: 660, fwhm_nm: 20, half_angle_deg: 15, vf_V: 1.85, if_A: 0.020, luminous_intensity_cd: [0.300, 0.400]}
  L-53SRC-B:  {family: Kingbright L-53SRC, colour: red, peak_nm: 660, fwhm_nm: 20, half_angle_deg: 15, vf_V: 1.85, if_A: 0.020, luminous_intensity_cd: [0.400, 0.500]}
  L-53SRC-C:  {family: Kingbright L-53SRC, colour: red, peak_nm: 660, fwhm_nm: 20, half_angle_deg: 15, vf_V: 1.85, if_A: 0.020, luminous_intensity_cd: [0.500, 1.000]}
  L-53SRC-DU: {family: Kingbright L-53SRC, colour: red, peak_nm: 660, fwhm_nm: 20, half_angle_deg: 15, vf_V: 1.85, if_A: 0.020, luminous_intensity_cd: [1.000, 1.300]}
  L-53SRC-DV: {family: Kingbright L-53SRC, colour: red, peak_nm: 660, fwhm_nm: 20, half_angle_deg: 15, vf_V: 1.85, if_A: 0.020, luminous_intensity_cd: [1.300, 1.600]}
  L-53SRC-DW: {family: Kingbright L-53SRC, colour: red, peak_nm: 660, fwhm_nm: 20, half_angle_deg: 15, vf_V: 1.85, if_A: 0.020, luminous_intensity_cd: [1.600, 2.000], note: "the study's LED"}
  L-53SRC-E:  {family: Kingbright L-53SRC, colour: red, peak_nm: 660, fwhm_nm: 20, half_angle_deg: 15, vf_V: 1.85, if_A: 0.020, luminous_intensity_cd: [2.000, 3.500]}
  L-53SRC-F:  {family: Kingbright L-53SRC, colour: red, peak_nm: 660, fwhm_nm: 20, half_angle_deg: 15, vf_V: 1.85, if_A: 0.020, luminous_intensity_cd: [3.500, 4.500]}
  L-53SGC:    {family: Kingbright L-53SGC, colour: green, peak_nm: 568, fwhm_nm: 30, half_angle_deg: 15, vf_V: 2.2, if_A: 0.020, luminous_intensity_cd: [0.100, 0.300]}
  hp-deep-red-660: {family: high-power, colour: red, peak_nm: 660, fwhm_nm: 20, half_angle_deg: 60, vf_V: 2.1, if_A: 0.350, wall_plug_efficiency: 0.40}
  hp-red-630:      {family: high-power, colour: red, peak_nm: 630, fwhm_nm: 18, half_angle_deg: 60, vf_V: 2.2, if_A: 0.350, wall_plug_efficiency: 0.30}
  hp-amber-590:    {family: high-power, colour: amber, peak_nm: 590, fwhm_nm: 15, half_angle_deg: 60, vf_V: 2.2, if_A: 0.350, wall_plug_efficiency: 0.15}
  hp-green-528:    {family: high-power, colour: green, peak_nm: 528, fwhm_nm: 32, half_angle_deg: 60, vf_V: 3.1, if_A: 0.350, wall_plug_efficiency: 0.22}
  hp-blue-470:     {family: high-power, colour: blue, peak_nm: 470, fwhm_nm: 25, half_angle_deg: 60, vf_V: 3.0, if_A: 0.350, wall_plug_efficiency: 0.35}
  hp-royal-blue-450: {family: high-power, colour: royal blue, peak_nm: 450, fwhm_nm: 20, half_angle_deg: 60, vf_V: 2.9, if_A: 0.350, wall_plug_efficiency: 0.50}
  hp-nir-850:      {family: high-power, colour: near-IR, peak_nm: 850, fwhm_nm: 30, half_angle_deg: 45, vf_V: 2.9, if_A: 1.000, wall_plug_efficiency: 0.35}
