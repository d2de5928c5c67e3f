"""Progress in logs: plain lines (no ``\\r`` frames) when the stream is not a terminal."""

from __future__ import annotations

import io

from rawsight_format.progress import PlainProgress, is_terminal, progress_bar, write_line


class FakeClock:
    def __init__(self, step_s: float) -> None:
        self.t, self.step_s = 0.0, step_s

    def __call__(self) -> float:
        self.t += self.step_s
        return self.t


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_plain_lines_every_ten_percent():
    log = io.StringIO()
    bar = progress_bar(range(40), desc="generate", stream=log, clock=FakeClock(0.5))
    assert isinstance(bar, PlainProgress) and not is_terminal(log)
    assert sum(1 for _ in bar) == 40
    text = log.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert len(lines) == 10  # 4, 8, ..., 40 of 40
    assert lines[0].startswith("generate: 4/40 items (10%), 2 items/s, ")  # 0.5 s each
    assert lines[0].endswith("0:18 left")  # 36 items at 2 items/s
    assert lines[-1].startswith("generate: 40/40 items (100%)") and "done in 0:20" in lines[-1]


def test_plain_lines_every_thirty_seconds_without_percent_steps():
    log = io.StringIO()
    bar = progress_bar(total=1000, desc="epoch 1/2", unit="step", stream=log,
                       every_percent=None, clock=FakeClock(7.0), leave=False)
    for _ in range(20):
        bar.update()
    bar.close()
    lines = log.getvalue().splitlines()
    # a line when 30 s passed since the last: steps 5, 10, 15, 20 (7 s each); none at close
    assert [int(line.split(" ")[2].split("/")[0]) for line in lines] == [5, 10, 15, 20]
    assert all("steps/s" in line and "left" in line for line in lines)


def test_unknown_total_and_disabled():
    log = io.StringIO()
    bar = PlainProgress(iter(range(3)), desc="predict", unit="input", stream=log, every_s=0.0,
                        clock=FakeClock(1.0))
    list(bar)
    assert log.getvalue().splitlines()[0] == "predict: 1 inputs, 1 inputs/s, 0:01 so far"
    quiet = io.StringIO()
    list(progress_bar(range(50), stream=quiet, disable=True))
    assert quiet.getvalue() == ""


def test_terminal_gets_tqdm_and_write_line_is_plain_in_a_log():
    from tqdm import tqdm

    term = Terminal()
    bar = progress_bar(total=3, stream=term)
    assert isinstance(bar, tqdm)
    bar.close()
    log = io.StringIO()
    write_line("failed: 000001: disk full", log)
    assert log.getvalue() == "failed: 000001: disk full\n"


def test_synth_runner_writes_plain_lines_to_a_redirected_stderr(capsys):
    from synth.dataset.runner import run_tasks

    def square(task):
        if task == 7:
            raise ValueError("bad item")
        return {"ids": [str(task)]}

    report = run_tasks(square, list(range(20)), [f"{k:06d}" for k in range(20)], desc="generate")
    err = capsys.readouterr().err
    assert len(report.done) == 19 and "000007" in report.failed
    assert "\r" not in err
    lines = err.splitlines()
    assert "failed: 000007: ValueError: bad item" in lines
    assert sum(line.startswith("generate: ") for line in lines) == 10
    assert lines[-1].startswith("generate: 20/20 items (100%)")
