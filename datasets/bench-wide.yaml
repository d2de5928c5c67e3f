# rawsight benchmark v1, wide training set (issue 21): the scenes of benchmark v1
# (datasets/bench.yaml: the same lighting, camera and exposure program; copied below, so
# keep the two in step) but 640 distinct training scenes with one capture each instead of
# 160 scenes with four: the same 640 training images and steps, four times the scenes
# (as datasets/bench-v2-wide.yaml is for v2). Seed 5, so no scene is one of v1's (seed 0:
# train/test; seed 1: sweeps). Rendered at 16 spp with Open Image Denoise's cleanAux mode
# (`render:` below; docs/rendering.md, "The denoiser at 16 spp": the denoised floor of 32
# spp on v1's scenes). It has no test split: models trained on it are tested on
# bench#test. Not images: datasets/README.md has the command.
#
# Everything not given here is scenes/street.yaml's default (the scene loader fills it).

benchmark:                       # read by people and datasets/README.md, passed through
  name: rawsight-bench-v1-wide
  sensor: datasets/bench-camera.yaml
  # synth generate --n 800 --captures-per-scene 1 --scenes split:train: the 640 training
  # scenes of an 800-scene draw (split by scene 640 / 160), one capture each
  train: {scenes: 800, captures_per_scene: 1, seed: 5, rendered: "split:train"}
  sizes:
    cpu-small: [300, 200, 16]    # 16 spp + cleanAux

render:
  denoiser_clean_aux: true       # OIDN cleanAux (issue 24): 16 spp at 32 spp's denoised floor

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
