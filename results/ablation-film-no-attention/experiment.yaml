format: rawsight-experiment
format_version: 1
experiment: table1
train: [datasets/bench#train]
test: [datasets/bench#test]
preset: cpu-small
seeds: [0]
kinds: [raw-cam]
overrides: {gate: film, attention: false}
recipe:
  epochs: 12
  batch: 4
  lr: 0.02
  schedule: cosine
  warmup_iters: 300
  backbone: resnet18
  augment: flip
  grad_clip: 10.0
  model_options: {box_batch_size_per_image: 64, box_head_width: 256, fpn_channels: 128,
    input_transform: sqrt, rpn_pre_nms_top_n_train: 600, rpn_post_nms_top_n_train: 300,
    rpn_pre_nms_top_n_test: 600, rpn_post_nms_top_n_test: 300}
  raw_representation: packed
  rgb_model_options: {min_size: 100, max_size: 150, input_transform: linear}
  eval_batch: 4
  gate: film
  attention: false
created_by: {rawsight: 0.1.0}
