train:
  data: [/work/main/datasets/bench#train]
  out: /work/main/runs/level-s1
  model: raw
  representation: packed
  val: [/work/main/datasets/bench#test]
  epochs: 12
  batch: 4
  lr: 0.02
  momentum: 0.9
  weight_decay: 0.0001
  schedule: cosine
  lr_steps: [8, 11]
  lr_gamma: 0.1
  warmup_iters: 300
  warmup_factor: 0.001
  backbone: resnet18
  backbone_weights: null
  gate: multiply
  attention: true
  model_options: {box_batch_size_per_image: 64, box_head_width: 256, fpn_channels: 128,
    input_transform: sqrt, rpn_pre_nms_top_n_train: 600, rpn_post_nms_top_n_train: 300,
    rpn_pre_nms_top_n_test: 600, rpn_post_nms_top_n_test: 300, input_level_percentile: 99.0}
  fit_image_stats: true
  augment: paste,flip
  augment_options: {}
  train_difficult: false
  camera_lr_factor: 10.0
  fill_policy: error
  seed: 1
  workers: 0
  device: cpu
  val_every: 1
  best_metric: map_50
  grad_clip: 10.0
  progress: false
  init_checkpoint: null
  samples_per_epoch: null
  amp: false
  per_image_sampling: false
  ema_decay: null
  ema_warmup_steps: 300
model:
  kind: raw
  backbone: resnet18
  num_classes: 4
  representation: packed
  gate: multiply
  attention: true
  encoder_hidden: 256
  norm: group
  trainable_layers: null
  stem: direct
  input_transform: sqrt
  input_level_percentile: 99.0
  pretrained_backbone: false
  image_mean: [0.2728468832100674, 0.4024918418080546, 0.40178594406410123, 0.3703602101015262]
  image_std: [0.19871932272888287, 0.27501858463120626, 0.27419444704543855, 0.26397448468511253]
  min_size: null
  max_size: null
  size_divisible: 32
  fpn_channels: 128
  anchor_sizes:
  - [9.51]
  - [19.02]
  - [38.04]
  - [76.08]
  - [152.16]
  aspect_ratios: [0.5, 1.0, 2.0]
  rpn_batch_size_per_image: 256
  rpn_pre_nms_top_n_train: 600
  rpn_post_nms_top_n_train: 300
  rpn_pre_nms_top_n_test: 600
  rpn_post_nms_top_n_test: 300
  box_batch_size_per_image: 64
  box_head_width: 256
  box_score_thresh: 0.05
  box_nms_thresh: 0.5
  box_detections_per_img: 100
  in_channels: 4
