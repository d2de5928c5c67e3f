# rawsight street scenes with the procedural assets only: scenes/street.yaml's defaults
# without its `assets:` section (a config without it never uses the asset library, and
# gives the scenes rawsight gave before the library). For machines without the library
# (`synth assets install` needs apt-get); `make demo` uses it there.
{}
