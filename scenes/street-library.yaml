# rawsight street scenes with library models mixed in: scenes/street.yaml's defaults plus
# its `assets:` and `textures:` sections switched on (see the comments at the end of scenes/street.yaml and
# docs/assets.md). Needs the asset library (`synth assets install`); without it this config
# is refused before anything is written. `synth generate` / `render` use it without --config
# when the library is installed (`synth doctor` says which config is the default).

assets:
  library_share: {car: 0.7, person: 0.6, bicycle: 0.5, prop: 0.6, vegetation: 0.5}
  vehicles: [0, 2]

textures:                        # procedural and library textures (docs/rendering.md, "Textures")
  enabled: true
  atlas_size: 1024
# Street context (docs/rendering.md, "Street context"): intersections with crosswalks,
# traffic lights, signs, bollards, fences, bike racks with bicycles, parked rows, street
# trees, clouds in the sky, sloped streets. Leaving out a key gives the value shown; leaving
# out the section draws none of it.
context:
  intersection_probability: 0.5   # a cross street ahead of the camera, 4 crosswalks
  cross_street_width_m: [6.0, 10.0]
  cross_street_distance_m: [12.0, 60.0]   # from the camera along the street
  traffic_lights: true            # at the intersection's corners and the mid-block crosswalk
  sign_poles: [1, 3]
  bollard_rows: [0, 2]
  fences: [0, 2]
  bike_racks: [0, 2]
  bicycles_per_rack: [1, 4]       # labelled bicycles parked at the hoops
  parked_rows: [1, 2]             # rows of marked bays at the curb
  parked_row_cars: [3, 6]         # bays per row (85 % occupied; labelled cars)
  street_trees_probability: 0.6   # per side
  street_tree_spacing_m: [7.0, 12.0]
  # Optional subsections (leave one out and its feature is off; docs/rendering.md):
  clouds:                         # a seeded cloud layer in the sky map (same illuminance)
    probability: 0.7
    cover: [0.15, 0.7]            # fraction of the sky
  slope:                          # the street climbs or falls at a constant grade
    probability: 0.5
    grade: [-0.08, 0.08]          # rise per metre along the street (8 % = 4.6 deg)
