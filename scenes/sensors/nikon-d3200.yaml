# Nikon D3200: the camera of PASCAL RAW (12-bit NEF, RGGB).
# Every value is {value, source}. "assumption: ..." marks what could not be sourced; those
# values were chosen to be physically consistent with the sourced ones (see the notes).
name: nikon-d3200
make: NIKON CORPORATION
model: NIKON D3200
description: >-
  24.2 MP DX CMOS (23.2 x 15.4 mm, 3.85 um), 12-bit raw, with the AF-S DX 18-55mm
  f/3.5-5.6G VR kit lens. ISO is calibrated so that the model's ISO 12232 saturation-based
  speed equals the nominal ISO (synth.sensor.model.SensorModel.saturation_iso).

resolution:
  value: [6016, 4000]
  source: >-
    Nikon D3200 specifications (Wikipedia 'Nikon D3200' infobox; photographylife.com
    announcement: image size 6,016 x 4,000). PASCAL RAW's NEFs hold about 6034 x 4012
    photosites including margins (PAPER.md).
pixel_pitch_um:
  value: 3.85
  source: "Wikipedia 'Nikon D3200': 23.2 mm x 15.4 mm DX CMOS, 3.85 um pixel size (23.2 mm / 6016)"
cfa_pattern:
  value: RGGB
  source: "PAPER.md (PASCAL RAW: 12-bit RGGB Bayer); LibRaw reports RGGB for D3200 NEFs"
adc_bits:
  value: 12
  source: "photographylife.com D3200 specifications: NEF (RAW) 12 bit"
black_level_dn:
  value: 0
  source: >-
    LibRaw src/tables/colordata.cpp (commit 158e635e), entry
    { LIBRAW_CAMERAMAKER_Nikon, "D3200", 0, 0xfb9, {...} }: t_black = 0
white_level_dn:
  value: 4025
  source: >-
    LibRaw src/tables/colordata.cpp (commit e419de08) D3200 entry: t_maximum = 0xfb9 = 4025,
    in dcraw's adobe_coeff table since dcraw 9.17 / rev. 1.454 (Dec 2012; LibRaw commit
    05eb80d1): the white level every real D3200 NEF reports through rawpy/LibRaw
    (raw.white_level), so PASCAL RAW's frames are normalised by it (detector prepare).
    darktable's rawspeed data/cameras.xml (commit 0ea84fac) gives <Sensor black="0"
    white="3880"/> for the D3200 12bit-compressed NEF, set in rawspeed commit 28ed0324 (Sep
    2016, "Nikon D3200: 12bit: proper white level, enable camera. Fixes #11138", from the
    camera owner's files). The two are not in conflict: rawspeed keeps one white level per
    camera, where the first channel clips (what highlight reconstruction needs), while
    dcraw/LibRaw's maximum is the top of the data. Nikon scales R and B digitally in camera,
    so the green sites clip lower than R and B (RawTherapee issue #4524; its camconst.json
    D800: G clips at 15779-15781, R and B at 16383, a ratio of 0.963, the D7000 likewise);
    4025 x 0.963 = 3877, i.e. 3880. So real D3200 NEFs clip at about 3880 in G and about
    4025 in R and B (inferred from the two tables; no D3200 NEF was available to measure).
    The model has one clip level for every channel and keeps 4025: R and B clip where real
    ones do and synthetic files carry the white level real ones do (the same normalisation);
    its G sites clip about 3.6 % (0.05 stop) later than a real D3200's
color_matrix:
  value: [0.7013, -0.1408, -0.0635, -0.5268, 1.2902, 0.2640, -0.1470, 0.2801, 0.7379]
  source: >-
    LibRaw src/tables/colordata.cpp D3200 entry { 7013,-1408,-635,-5268,12902,2640,-1470,2801,7379 }
    / 10000 (Adobe DNG Converter matrix, XYZ D65 -> camera); dcraw's adobe_coeff has the same
quantum_efficiency_green:
  value: 0.38
  source: >-
    assumption: mean QE of the green channel over 500-600 nm (peak ~0.5 near 530 nm for
    2012 front-side-illuminated APS-C CMOS). The full 3 x 3 colour response is derived from
    color_matrix so that camera RGB = ColorMatrix @ XYZ (synth.sensor.profiles.colour_response_from_matrix)
full_well_e:
  value: 24000
  source: >-
    assumption: ~1600 e-/um^2 for a 3.85 um Exmor-class pixel; set just above the
    23,440 e- that reach the white level at base ISO, so base ISO clips at the ADC, not the well
iso:
  value: {base: 100, min: 100, max: 12800}
  source: "Wikipedia 'Nikon D3200': ISO 100-6400 in 1 EV steps, up to 12800 as boost (Hi 1); Nikon D3200 User's Manual p. 51"
conversion_gain_dn_per_e_at_base_iso:
  value: 0.1717
  source: >-
    assumption: chosen so that the ISO 12232 saturation-based speed of the model is ISO 100
    (78 / H_sat with H_sat = 0.78 lux s of D65 light bringing green to 4025 DN:
    23,440 e- -> 0.1717 DN/e-, i.e. 5.8 e-/DN). Gain is proportional to ISO.
read_noise_e:
  value: {pre_amplifier: 2.0, post_amplifier_at_base_iso: 4.2}
  source: >-
    assumption: total 4.65 e- at ISO 100 gives ~12.3 stops of per-pixel engineering dynamic
    range (23,440 / 4.65), in line with the ~13 EV raw dynamic range reviews report
    (amateurphotographer.co.uk D3200 review: 'around 13EV'); the split into a small
    pre-amplifier part and a larger downstream (ADC) part is typical of Sony/Nikon CMOS
    of that generation (falls to ~2.0 e- at high ISO)
dark_current_e_per_s:
  value: 0.1
  source: "assumption: typical of CMOS image sensors at ~25 C"
prnu_fraction:
  value: 0.006
  source: "assumption: 0.6 % PRNU, typical EMVA 1288 results for CMOS sensors (0.5-1 %)"
dsnu_e:
  value: 0.5
  source: "assumption: small fixed offset non-uniformity after on-chip black clamping"
row_noise_e:
  value: 0.0
  source: "assumption: no visible banding at low ISO in D3200 reviews; row noise off"
exposure_time_s:
  value: [0.00025, 30.0]
  source: "Wikipedia 'Nikon D3200': shutter speed 30 s to 1/4000 s in 1/2 or 1/3 stops"
lens:
  value:
    name: AF-S DX NIKKOR 18-55mm f/3.5-5.6G VR
    focal_length_mm: [18.0, 55.0]
    f_number_min: [3.5, 5.6]
    f_number_max: [22.0, 36.0]
    transmission: 0.9
  source: >-
    assumption: the D3200 kit lens (18-55 mm, f/3.5-5.6, minimum aperture f/22-36 per its
    published specifications, not verified here); PASCAL RAW says camera and lens were
    shared by all images but not which lens. Transmission 0.9: the value ISO 2720 /
    ISO 12232 assume for photographic lenses
fixed_pattern_seed: 3200
