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
LINE = re.compile(r"atlas: (\d+)/(\d+) sims \((\d+)%, (\d+\.\d) s\)$")


def test_log_gets_a_line_per_tenth_and_the_last(tmp_path, capsys):
    out = tmp_path / "a"
    assert main(["atlas", str(TWO_ROD), *GRID, "--out", str(out)]) == 0
    err = capsys.readouterr().err.splitlines()
    bars = [LINE.match(line) for line in err if re.match(r"atlas: \d", line)]
    assert all(bars) and len(bars) == 11  # 0 %, 10 %, ..., 100 %: 40 points in batches of 2
    done = [int(m.group(1)) for m in bars]
    assert done == sorted(done) and done[0] == 0 and done[-1] == 40
    assert all(m.group(2) == "40" for m in bars)
    assert [int(m.group(3)) for m in bars] == [round(100 * d / 40) for d in done]
    assert [10 * d // 40 for d in done] == list(range(11))  # one line per tenth, no more
    seconds = [float(m.group(4)) for m in bars]
    assert seconds == sorted(seconds)
    assert err[-1].startswith("atlas: wrote atlas.csv") and "40 points (0 already on disk, 40 computed" in err[-1]
    # a second run over a finished atlas: everything resumed, one line at 100 %
    assert main(["atlas", str(TWO_ROD), *GRID, "--out", str(out)]) == 0
    err = capsys.readouterr().err.splitlines()
    bars = [LINE.match(line) for line in err if re.match(r"atlas: \d", line)]
    assert bars and all(bars) and int(bars[-1].group(1)) == 40
    assert "40 points (40 already on disk, 0 computed" in err[-1]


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
    draws = [d for d in text.split("\r") if d.startswith("atlas:") and "|" in d]  # tqdm's bar, redrawn
    assert draws, text
    last = draws[-1].split("\x1b")[0]
    m = re.search(r"(\d+)/(\d+) \[", last)
    assert m and m.group(1) == m.group(2) == "40", last
    assert "100%" in last
