# rawsight street scenes with library models mixed in: scenes/street.yaml's defaults plus
# its `assets:` and `textures:` sections switched on (see the comments at the end of scenes/street.yaml and
# docs/assets.md). Needs the asset library (`synth assets install`); without it this config
# is refused before anything is written. `make demo` uses it when the library is installed.

assets:
  library_share: {car: 0.7, person: 0.6, bicycle: 0.5, prop: 0.6, vegetation: 0.5}
  vehicles: [0, 2]

textures:                        # procedural and library textures (docs/rendering.md, "Textures")
  enabled: true
  atlas_size: 1024
