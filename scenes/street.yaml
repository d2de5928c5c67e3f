# rawsight default street scene (synth render --config scenes/street.yaml).
# Copy this file and edit it; no code changes needed. Units are in the key names.
# A range is [min, max] (or one value); values are drawn uniformly, or log-uniformly where
# noted. Bad values are rejected with the key, the value and the allowed range.
# Sections other than objects/street/lighting/camera/labels/render/assets/textures (e.g. `exposure`, read
# by the sensor model) are passed through untouched.

objects:
  car:
    count: [2, 6]                 # cars placed in view (fewer if no free spot is found)
    styles: {sedan: 0.5, suv: 0.3, van: 0.2}   # relative weights
    moving_fraction: 0.5          # the rest are parked at the curb
    speed_m_s: [3.0, 14.0]
    distance_m: [4.0, 45.0]       # from the camera, along the ground
  person:
    count: [1, 5]                 # pedestrians (riders come with bicycles)
    height_m: [1.5, 1.95]
    walking_fraction: 0.6         # the rest stand
    speed_m_s: [0.8, 1.8]
    crossing_fraction: 0.15       # on the road instead of the sidewalk
    distance_m: [3.0, 30.0]
  bicycle:
    count: [0, 3]
    ridden_fraction: 0.6          # ridden bicycles carry a person (labelled as both)
    speed_m_s: [2.0, 7.0]
    distance_m: [3.0, 30.0]
  distractors:
    poles: [2, 6]                 # sign posts (street lamps come with the street)
    boxes: [1, 4]                 # crates, utility boxes, bins
    vegetation: [1, 5]            # bushes and trees
    buildings_per_side: [3, 6]
  placement_tries: 300            # rejection-sampling attempts per object
  in_view_margin: 0.05            # object centres at least this fraction inside the frame
  max_frame_fraction: 0.8         # target height <= this x frame height (length <= 1.25 x this x width)

street:
  lanes: [2, 4]
  lane_width_m: [2.8, 3.6]
  sidewalk_width_m: [2.0, 5.0]
  curb_height_m: [0.10, 0.16]
  length_m: 220.0
  building_height_m: [6.0, 24.0]
  building_setback_m: [0.0, 3.0]
  crosswalk_probability: 0.3

lighting:
  kinds: {sunsky: 0.55, overcast: 0.25, night: 0.2}   # relative weights
  sun_elevation_deg: [-6.0, 75.0]     # sunsky; below 0: twilight (to -6: civil dusk), sky only
  sun_azimuth_deg: [0.0, 360.0]       # from +z (street axis) towards +x
  turbidity: [2.0, 5.0]
  overcast_illuminance_lux: [1000.0, 25000.0]         # log-uniform
  night_sky_luminance_cd_m2: [0.001, 0.02]            # log-uniform (urban sky glow)
  lamps_on_below_lux: 400.0           # street lamps and car lights on below this
  lamp_spacing_m: [20.0, 35.0]
  lamp_height_m: [6.0, 9.0]
  lamp_intensity_cd: [800.0, 3000.0]                  # log-uniform, straight down
  headlight_intensity_cd: [6000.0, 20000.0]           # log-uniform, per headlight
  parked_lights_on_fraction: 0.1

camera:
  sensor_width_mm: 23.2               # Nikon D3200 APS-C (PASCAL RAW's camera)
  sensor_height_mm: 15.4
  focal_length_mm: [18.0, 55.0]       # the kit zoom
  f_number: [2.8, 16.0]               # log-uniform
  exposure_time_s: [0.0005, 0.033]    # log-uniform; the sensor model may override
  focus_on_object_fraction: 0.8       # else a focus distance from the range below
  focus_distance_m: [3.0, 40.0]       # log-uniform
  modes: {car_mounted: 0.5, handheld: 0.5}            # relative weights
  car_mounted:
    height_m: [1.2, 1.6]
    yaw_deg: [-6.0, 6.0]
    pitch_deg: [-4.0, 2.0]
  handheld:                           # PASCAL-RAW-like: standing on the sidewalk
    height_m: [1.35, 1.8]
    yaw_deg: [10.0, 70.0]             # turned from the street axis towards the road
    pitch_deg: [-7.0, 3.0]
    roll_deg: [-2.0, 2.0]

labels:
  # visible pixels as a fraction of the frame's area, so the labels do not depend on the
  # rendered resolution (0.001 of 300 x 200 = 60 px; of 600 x 400 = 240 px)
  drop_below_frame_fraction: 0.0002   # fewer visible pixels: no label (at least 4 px)
  difficult_below_frame_fraction: 0.001  # fewer: labelled difficult (about a W/32 x H/32 patch)
  difficult_above_occlusion: 0.85     # more occluded: labelled difficult

render:
  max_depth: 5                        # path length (4 bounces; 6 changes the mean < 0.05 %)
  denoise: true                       # Intel Open Image Denoise with albedo + normal
  measure_denoised_noise: false       # denoise both parts too, to measure the residual
                                      # (2 more denoiser passes; not written to meta files;
                                      # benchmarks/bench_render.py measures it)
  russian_roulette_depth: 2           # paths may end at random from this depth on (unbiased;
                                      # 5 = never at max_depth 5; bench_generate.py)
  max_subframes: 16                   # motion blur: at most this many sub-frames
  subframe_blur_px: 1.0               # one sub-frame per this much image motion
  # denoiser_clean_aux: false         # OIDN cleanAux: the guides taken as noise-free; at
  #                                   # 16 spp it holds the denoised floor of 32 spp (issue 24)
  # guide_spp: 8                      # samples per pixel of the albedo / normal guides

# assets: library models mixed with the procedural ones (the asset library, docs/assets.md;
# `synth assets install`). This file has no `assets:` section, so its scenes are procedural
# only, like every config written before the library (datasets/bench.yaml = rawsight-bench-v1
# keeps its scenes byte for byte) and like the default on a machine without the library.
# scenes/street-library.yaml is this file with the section below switched on (`make demo`
# uses it when the library is installed; datasets/bench-v2.yaml has it too). With the
# section, a machine without the library refuses the config in one sentence (never another
# scene for the same seed). Every choice is drawn from the scene's seeded generator; a slot
# at 0 draws nothing. Leaving out a key gives the value shown.
#
# assets:
#   library_share:              # probability that one object of the slot is a library model
#     car: 0.7                  # 11 cars (sedans, small cars, an SUV, vans), at their own size, on lanes / at the curb
#     person: 0.6               # pedestrians (sidewalks, crossings): 16 standing persons, still; riders stay procedural
#     bicycle: 0.5              # parked bicycles on the sidewalks (2); ridden ones stay procedural with their rider
#     prop: 0.6                 # a sidewalk box -> a bench, bin, hydrant, mailbox, railing, fence, planter, rock or cone
#     vegetation: 0.5           # a tree or bush -> a library tree or hedge
#   vehicles: [0, 2]            # library trucks, buses, motorbikes per scene (distractors, placed like cars)

# textures: procedural and library textures (docs/rendering.md, "Textures"). Absent here, so
# every surface is one flat colour, as in every config written before textures (v1 keeps
# its scenes and bytes). With the section, the road is asphalt (cracks, patches, manholes,
# worn tracks), the sidewalks pavers, building fronts framed windows, doors and shop
# fronts, car paint weathered, clothing patterned, and library models show their own
# textures; the scene is the flat one plus one more draw (its tiles' seed, drawn last).
# scenes/street-library.yaml and datasets/bench-v2.yaml switch it on.
#
# textures:
#   enabled: true               # false: flat colours (the same scenes as without the section)
#   atlas_size: 1024            # texels per side of each BSDF family's atlas: 256, 512, 1024 or 2048
#
# context: street furniture and layout (docs/rendering.md, "Street context"): off without
# this section (so this file and datasets/bench.yaml draw none of it); on in
# scenes/street-library.yaml and datasets/bench-v2.yaml. Keys and defaults:
#
# context:
#   intersection_probability: 0.5       # a cross street ahead with four crosswalks
#   cross_street_width_m: [6.0, 10.0]
#   cross_street_distance_m: [12.0, 60.0]
#   traffic_lights: true                # at the intersection's corners, the mid-block crosswalk
#   sign_poles: [1, 3]
#   bollard_rows: [0, 2]
#   fences: [0, 2]
#   bike_racks: [0, 2]
#   bicycles_per_rack: [1, 4]           # labelled bicycles at the hoops
#   parked_rows: [1, 2]                 # rows of marked bays at the curb
#   parked_row_cars: [3, 6]             # bays per row (85 % hold a labelled car)
#   street_trees_probability: 0.6       # per side
#   street_tree_spacing_m: [7.0, 12.0]
