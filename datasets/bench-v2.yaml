# rawsight synthetic benchmark v2: v1 (datasets/bench.yaml: the same camera, lighting and
# exposure program, the same sizes) with the asset library on (issue 22): library cars,
# persons, parked bicycles, trucks / buses / motorbikes, street props and trees mixed with
# the procedural objects (the `assets:` section; docs/assets.md), textures on (`textures:`;
# docs/rendering.md), and other seeds (2 for
# train/test, 3 for the sweeps), so no v2 scene is a v1 scene. v1 stays defined and
# unchanged (a config without `assets:` is procedural). Needs `synth assets install`; on a
# machine without the library this config is refused (never other scenes for its seeds).
# Datasets built from it ship CREDITS.md (the CC-BY attributions of the models shown).
# Not images: datasets/README.md has the commands.
#
# Everything not given here is the built-in default (scenes/street.yaml's values).

benchmark:                       # read by people and datasets/README.md, passed through
  name: rawsight-bench-v2
  sensor: datasets/bench-camera.yaml
  # synth generate --n 200 --captures-per-scene 4: 200 renders, 4 raw captures each (own
  # exposure and noise) = 800 images; split by scene 160 / 40 = splits/train.txt 640 images,
  # splits/test.txt 160 (all captures of a scene in one split)
  train_test: {scenes: 200, captures_per_scene: 4, seed: 2}
  sweeps: {scenes: 60, seed: 3}  # synth sweep: other scenes than train/test (seed 3)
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

assets:
  library_share: {car: 0.7, person: 0.6, bicycle: 0.5, prop: 0.6, vegetation: 0.5}
  vehicles: [0, 2]

textures:                        # procedural and library textures (docs/rendering.md, "Textures")
  enabled: true
  atlas_size: 1024
context:                         # street context (issue 22 part 3; docs/rendering.md)
  intersection_probability: 0.5
  traffic_lights: true
  sign_poles: [1, 3]
  bollard_rows: [0, 2]
  fences: [0, 2]
  bike_racks: [0, 2]
  bicycles_per_rack: [1, 4]
  parked_rows: [1, 2]
  parked_row_cars: [3, 6]
  street_trees_probability: 0.6
