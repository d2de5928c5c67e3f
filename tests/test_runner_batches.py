"""``--workers``: a worker process makes one renderer per batch of tasks, not per task
(issue 24: a renderer per scene made ``--workers 2`` 0.61x of one process)."""

from __future__ import annotations

from synth.render.sampling import power_of_two_split
from synth.dataset.runner import BATCHES_PER_WORKER, batches, run_batch


class Factory:
    def __init__(self):
        self.made = 0

    def __call__(self, task):
        self.made += 1
        return f"renderer {self.made}"


def work(task, renderer):
    if task == "bad":
        raise ValueError("bad item")
    return (task, renderer)


def test_one_renderer_serves_a_whole_batch_and_a_bad_task_does_not_stop_it():
    factory = Factory()
    out = run_batch(work, ["a", "bad", "c"], factory)
    assert factory.made == 1
    assert out == [(("a", "renderer 1"), None), (None, "ValueError: bad item"),
                   (("c", "renderer 1"), None)]


def test_batches_cover_every_task_once_a_few_per_worker():
    for n, workers in ((1, 2), (7, 2), (200, 2), (201, 3)):
        rs = batches(n, workers)
        assert [i for r in rs for i in r] == list(range(n))
        assert len(rs) <= workers * BATCHES_PER_WORKER


def test_sub_frame_counts_are_powers_of_two_and_sum_to_the_part():
    for n in (1, 2, 5, 16, 25, 32, 100):
        for k in range(1, n + 1):
            split = power_of_two_split(n, k)
            assert len(split) == k and sum(split) == n and min(split) >= 1
            if n.bit_count() <= k:  # possible: every count a power of two
                assert all(c & (c - 1) == 0 for c in split), (n, k, split)
