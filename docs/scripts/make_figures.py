"""Regenerate the documentation's figures from the commands and examples of the repository.

Run from the repository root: ``python docs/scripts/make_figures.py [NAME ...]`` (no name: all). Each
figure is made by the same public command or function a reader would use, into a temporary directory,
then copied to ``docs/figures/``. Nothing here is pasted by hand. The atlas takes about 30 s on 2 cores,
the reproduction about 15 s; the others a few seconds each.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FIGURES = ROOT / "docs" / "figures"


def _cli(*args: str) -> None:
    exe = shutil.which("fraccrash", path=str(Path(sys.executable).parent)) or "fraccrash"
    subprocess.run([exe, *args], check=True, cwd=ROOT)


def _copy(src: Path, name: str) -> None:
    shutil.copyfile(src, FIGURES / name)
    print(f"docs/figures/{name}")


def two_rod(tmp: Path) -> None:
    _cli("simulate", "examples/paper-two-rod-fractional.toml", "--out", str(tmp / "sim"))
    _copy(tmp / "sim" / "trajectory.png", "two-rod-fractional.png")


def paper_vs_gl(tmp: Path) -> None:
    _cli("compare", "examples/paper-two-rod-fractional.toml", "--out", str(tmp / "cmp"),
         "--dt", "1e-4,1e-5,1e-6")
    _copy(tmp / "cmp" / "compare.png", "paper-vs-gl.png")


def reproduce(tmp: Path) -> None:
    _cli("reproduce", "--out", str(tmp / "rep"))
    for k in (3, 4, 5, 6):
        _copy(tmp / "rep" / f"fig{k}.png", f"reproduce-fig{k}.png")


def atlas(tmp: Path) -> None:
    _cli("atlas", "examples/paper-two-rod-fractional.toml", "--scheme", "gl",
         "--vary", "friction.mu=0:10:101", "--vary", "short.engage_time=0:0.14:71", "--t-end", "1.0",
         "--workers", "2", "--out", str(tmp / "atlas"))
    _copy(tmp / "atlas" / "atlas.png", "atlas-paper.png")


def pulse_si(tmp: Path) -> None:
    import fraccrash as fc
    from fraccrash.pulse import write_result_iso_mme

    result = fc.simulate(fc.load_model(str(ROOT / "examples" / "paper-two-rod-fractional-si.toml")))
    folder = write_result_iso_mme(result, tmp / "iso")
    _cli("pulse", str(folder), "--cfc", "180", "--out", str(tmp / "pulse"))
    _copy(tmp / "pulse" / "pulse.png", "pulse-two-rod-si.png")
    _copy(tmp / "pulse" / "force_crush.png", "pulse-two-rod-si-force-crush.png")


FIGURE_SETS = {"two-rod": two_rod, "paper-vs-gl": paper_vs_gl, "reproduce": reproduce, "atlas": atlas,
               "pulse-si": pulse_si}


def main(names: list[str]) -> None:
    unknown = sorted(set(names) - set(FIGURE_SETS))
    if unknown:
        sys.exit(f"unknown figure set(s) {unknown}; choose from {sorted(FIGURE_SETS)}")
    FIGURES.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name in names or list(FIGURE_SETS):
            FIGURE_SETS[name](Path(tmp))


if __name__ == "__main__":
    main(sys.argv[1:])
