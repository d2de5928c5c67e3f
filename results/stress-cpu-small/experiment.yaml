format: rawsight-experiment
format_version: 1
experiment: stress
runs: [runs/table1-cpu-small]
sweeps: [datasets/bench-sweep-iso, datasets/bench-sweep-exposure]
split: null
batch: 4
created_by: {rawsight: 0.1.0}
