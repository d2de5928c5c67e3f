# rawsight synthetic benchmark: the scene config (plus its seeds and sizes, `benchmark:`).
# Not images: datasets/README.md has the commands that build them from this file and the
# camera profile datasets/bench-camera.yaml (Nikon D3200 sensor, 18-35 mm f/1.8 zoom).
#
# What makes it a benchmark for camera-parameter detectors: the camera settings vary as
# widely as real photos' do, over day, dusk and night: ISO 100-6400, exposure 1/4000-1/8 s,
# f/1.8-f/16, 18-35 mm. The camera meters each scene and follows a program line with
# auto-ISO (synth/exposure.py, `mode: auto`), with a wide per-image exposure error
# (+-1.5 stops) and program shift (+-3 stops): the same raw brightness arises from bright
# light at a short exposure or dim light at ISO 6400 (much noisier), a sharp frame at
# f/16 or a shallow one at f/1.8; night frames hit the 1/8 s and ISO 6400 limits and come
# out under-exposed. Raw data alone does not tell these apart; the EXIF settings do.
#
# Everything not given here is scenes/street.yaml's default (the scene loader fills it).

benchmark:                       # read by people and datasets/README.md, passed through
  name: rawsight-bench-v1
  sensor: datasets/bench-camera.yaml
  # synth generate --n 200 --captures-per-scene 4: 200 renders, 4 raw captures each (own
  # exposure and noise) = 800 images; split by scene 160 / 40 = splits/train.txt 640 images,
  # splits/test.txt 160 (all captures of a scene in one split)
  train_test: {scenes: 200, captures_per_scene: 4, seed: 0}
  sweeps: {scenes: 60, seed: 1}  # synth sweep: other scenes than train/test (seed 1)
  sizes:                         # --width x --height --spp per preset (same scenes)
    cpu-small: [300, 200, 32]    # detector experiment table1 --preset cpu-small
    paper: [600, 400, 64]        # the paper's 400 x 600 frames (--preset paper)

lighting:
  kinds: {sunsky: 0.45, overcast: 0.25, night: 0.30}   # day, dusk (sun below 0 deg), night
  sun_elevation_deg: [-6.0, 75.0]
  overcast_illuminance_lux: [500.0, 25000.0]           # log-uniform: dull to bright overcast
  night_sky_luminance_cd_m2: [0.001, 0.02]

camera:
  focal_length_mm: [18.0, 35.0]       # the lens of bench-camera.yaml
  f_number: [1.8, 16.0]               # (replaced by the exposure program below)
  exposure_time_s: [0.00025, 0.125]   # 1/4000 - 1/8 s (replaced by the exposure program)

exposure:
  mode: auto
  metering: incident                  # free: from the scene's lighting, no pre-render
  ev_compensation: {uniform: [-1.5, 1.5]}      # stops; per image (metering/user error)
  program_shift_stops: {uniform: [-3.0, 3.0]}  # aperture <-> shutter trade per image
  auto_iso_max: 6400
  handheld_limit_s: reciprocal        # ISO rises before the shutter passes 1/(35 mm equiv.)
