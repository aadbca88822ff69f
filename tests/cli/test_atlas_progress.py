"""The atlas command's progress display: a line per 10 % in a log, one line redrawn in place on a terminal."""

import os
import re
import subprocess
import sys
from pathlib import Path

from fraccrash.cli import main

ROOT = Path(__file__).resolve().parents[2]
TWO_ROD = ROOT / "examples" / "paper-two-rod-fractional.toml"
GRID = ["--vary", "friction.mu=0:8:40", "--batch-size", "2", "--dt", "1e-3"]
LINE = re.compile(r"atlas \[([#.]{30})\] (\d+)/(\d+) +(\d+)%  [\d,]+ sims/s \([\d,]+/min\)  remaining (--:--|\d\d:\d\d)"
                  r"(, (\d+) resumed)?$")


def test_log_gets_a_line_per_tenth_and_the_last(tmp_path, capsys):
    out = tmp_path / "a"
    assert main(["atlas", str(TWO_ROD), *GRID, "--out", str(out)]) == 0
    err = capsys.readouterr().err.splitlines()
    bars = [LINE.match(line) for line in err if line.startswith("atlas [")]
    assert all(bars) and len(bars) == 11  # 0 %, 10 %, ..., 100 %: 40 points in batches of 2
    done = [int(m.group(2)) for m in bars]
    assert done == sorted(done) and done[0] == 0 and done[-1] == 40
    assert [int(m.group(4)) for m in bars] == [round(100 * d / 40) for d in done]
    assert [m.group(1).count("#") for m in bars] == [round(30 * d / 40) for d in done]
    assert bars[-1].group(5) == "00:00" and bars[0].group(5) == "--:--"
    assert err[-1].startswith("atlas: 40 points (0 already on disk, 40 computed")
    # a second run over a finished atlas: everything resumed
    assert main(["atlas", str(TWO_ROD), *GRID, "--out", str(out)]) == 0
    bars = [LINE.match(line) for line in capsys.readouterr().err.splitlines() if line.startswith("atlas [")]
    assert bars and all(bars) and bars[-1].group(7) == "40"


def test_terminal_gets_one_line_redrawn_in_place(tmp_path):
    master, slave = os.openpty()
    try:
        proc = subprocess.Popen([sys.executable, "-m", "fraccrash", "atlas", str(TWO_ROD), *GRID,
                                 "--out", str(tmp_path / "a")], stdout=subprocess.DEVNULL, stderr=slave)
        os.close(slave)
        chunks = []
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:   # EIO: the child closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        assert proc.wait(timeout=300) == 0
    finally:
        os.close(master)
    text = b"".join(chunks).decode()
    draws = [d for d in text.split("\r") if d.startswith("atlas [")]
    assert draws, text
    assert all(d.split("\x1b[K")[0].rstrip("\n") for d in draws)
    last = draws[-1].split("\x1b[K")[0]
    m = LINE.match(last)
    assert m and m.group(2) == m.group(3) == "40", last
    # the bar's line is ended once, before the summary
    assert "\x1b[K\n" in text or "\x1b[K\r\n" in text
    assert "atlas: 40 points" in text
