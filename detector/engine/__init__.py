"""Training, evaluation and prediction engines (the library behind ``detector train``,
``detector evaluate`` and ``detector predict``).

Training: :mod:`.config` (``TrainConfig``, the lr schedule, ``--set``), :mod:`.trainer`
(``TrainerBase``: the loop and the hook interface), :mod:`.hooks` (logging, camera-branch
statistics, validation, checkpoints, the non-finite-loss guard), :mod:`.train_step` (one
optimiser step), :mod:`.train` (``train()``: a run from its config), with
:mod:`.anchor_fit`, :mod:`.camera_branch` and :mod:`.distributed`.
"""
