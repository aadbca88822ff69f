"""ISO/TS 13499 (ISO-MME) tests: a folder, its .zip archive, its .mme file or one Channel/*.NNN data file
(see :mod:`fraccrash.pulse.readers`)."""

from __future__ import annotations

import fnmatch
import math
import re
from pathlib import Path

import numpy as np

from ...errors import InputError
from ._common import Pulse, _float, _metadata_number, _read_text, check_uniform, decode_text, parse_unit

FILTER_CLASSES = {"A": 1000, "B": 600, "C": 180, "D": 60}
"""ISO-MME filter class (16th character of the channel code) -> the CFC the data already carry."""
UNFILTERED_CLASSES = ("0", "P")
"""Filter classes of data as measured: ``0`` (no filter) and ``P`` (only the laboratory's prefilter)."""
VEHICLE_STRUCTURE_ACCEL_X = "10??????????ACX?"
"""ISO-MME code pattern of a vehicle structure longitudinal acceleration: test object 1, position 0
(the structure, not an occupant position), any main and fine location, dimension AC, direction X."""


class _Tree:
    """The files of an ISO-MME test, in a folder or in a .zip archive, by path relative to its root."""

    def __init__(self, root: Path, source: str):
        self.root, self.source = root, source
        self.zip = None
        if root.is_file() and root.suffix.lower() == ".zip":
            import zipfile

            try:
                self.zip = zipfile.ZipFile(root)
                names = [n.replace("\\", "/") for n in self.zip.namelist()]
            except (zipfile.BadZipFile, OSError) as exc:
                raise InputError("", f"not a readable .zip archive ({exc})", source) from None
            self._members = {n: orig for n, orig in zip(names, self.zip.namelist()) if not n.endswith("/")}
            self.files = sorted(self._members)
        else:  # the test's own files only: its top level and its Channel/ folder (never a deep walk)
            files = []
            if root.is_dir():
                for q in root.iterdir():
                    if q.is_file():
                        files.append(q.name)
                    elif q.is_dir() and q.name.lower() == "channel":
                        files += [f"{q.name}/{c.name}" for c in q.iterdir() if c.is_file()]
            self.files = sorted(files)

    def read(self, rel: str) -> str:
        if self.zip is not None:
            return decode_text(self.zip.read(self._members[rel]))
        return _read_text(self.root / rel)

    def label(self, rel: str) -> str:
        return rel.rsplit("/", 1)[-1]


_CHANNEL_KEYS = ("channel code", "channel frequency class", "reference channel", "reference channel name",
                 "number of samples", "sampling interval", "time of first sample", "unit", "start offset interval",
                 "end offset interval")
"""The channel header keys the reader takes a value from."""


def _parse_header_lines(lines: list[str]) -> tuple[dict[str, str], list[tuple[str, str]], int]:
    """``key :value`` lines -> (first value per key, all pairs, index of the first non-header line)."""
    first: dict[str, str] = {}
    pairs: list[tuple[str, str]] = []
    for i, line in enumerate(lines):
        s = line.strip()
        if s == "":
            continue
        if ":" not in s:
            return first, pairs, i
        key, value = s.split(":", 1)
        key = key.strip()
        pairs.append((key, value.strip()))
        first.setdefault(key.lower(), value.strip())
    return first, pairs, len(lines)


def _no(value: str | None) -> bool:
    return value is None or value.strip().upper() in ("", "NOVALUE")


def _test_files(tree: _Tree, mme_rel: str | None) -> tuple[str, str, list[str]]:
    """(.mme file, the folder holding it, its Channel/ data files) within the tree."""
    mmes = [f for f in tree.files if f.lower().endswith(".mme")]
    if mme_rel is None:
        if not mmes:
            hint = (" (an NHTSA EV5 archive holds X-Y curve files: extract one and pass it with `unit`)"
                    if any(f.lower().endswith(".ev5") for f in tree.files) else "")
            raise InputError("", f"no ISO-MME .mme test file in {tree.root.name}{hint}", tree.source)
        if len(mmes) > 1:
            raise InputError("", f"several ISO-MME .mme test files: {', '.join(mmes)}", tree.source)
        mme_rel = mmes[0]
    base = mme_rel.rsplit("/", 1)[0] + "/" if "/" in mme_rel else ""
    stem = mme_rel.rsplit("/", 1)[-1].rsplit(".", 1)[0].lower()
    chan = [f for f in tree.files if f.lower().startswith((base + "channel/").lower())]
    if not chan:
        raise InputError("", "ISO-MME test has no Channel/ subfolder", tree.source)
    mine = [f for f in chan if f.rsplit("/", 1)[-1].rsplit(".", 1)[0].lower() == stem]
    return mme_rel, base, mine or chan


def _iso_channels(tree: _Tree, chan_files: list[str]) -> dict[str, str]:
    """Channel code -> data file, from the .chn list (or the data files' own headers)."""
    data_files = {f.rsplit(".", 1)[1]: f for f in chan_files if re.fullmatch(r".*\.\d{3}", f)}
    chn = [f for f in chan_files if f.lower().endswith(".chn")]
    out: dict[str, str] = {}
    if chn:
        first, pairs, _ = _parse_header_lines(tree.read(chn[0]).splitlines())
        for key, value in pairs:
            m = re.fullmatch(r"name of channel\s+(\d+)", key.strip().lower())
            if not m:
                continue
            code = value.split("/", 1)[0].strip()
            num = f"{int(m.group(1)):03d}"
            if num not in data_files:
                raise InputError("", f"channel {num} ({code}) listed in {tree.label(chn[0])} has no data file",
                                 tree.source)
            if code.upper() in out:
                raise InputError(tree.label(chn[0]), f"channel code {code} is listed twice (channels "
                                 f"{out[code.upper()].rsplit('.', 1)[1]} and {num}): each channel code must be "
                                 "unique", tree.source)
            out[code.upper()] = data_files[num]
        if "number of channels" in first:
            declared = first["number of channels"].strip()
            if declared.isdigit() and int(declared) != len(out):
                raise InputError(tree.label(chn[0]), f"declares {declared} channels but lists {len(out)}",
                                 tree.source)
    else:
        for _num, f in sorted(data_files.items()):
            head, _, _ = _parse_header_lines(tree.read(f).splitlines()[:80])
            code = head.get("channel code")
            if code:
                out[code.strip().upper()] = f
    if not out:
        raise InputError("", "no channels found in the test's Channel/ folder", tree.source)
    return out


def pick_vehicle_channel(codes: list[str], channel: str | None, source: str) -> str:
    """The channel to read: ``channel`` (``?`` wildcards) or the vehicle's longitudinal acceleration.

    Default: among the vehicle's structure channels (:data:`VEHICLE_STRUCTURE_ACCEL_X`: test object 1,
    position 0, AC, X; the dummies' channels have positions 1-9), the CG (main location ``VEHC``, fine
    location ``CG``) if there is one, then the data as measured (filter class ``0`` or ``P``) over
    filtered copies. Still more than one is an error listing them.
    """
    if channel is not None:
        pat = channel.strip().upper()
        hits = [c for c in codes if fnmatch.fnmatchcase(c, pat)]
        if len(hits) != 1:
            what = "no channel matches" if not hits else f"{len(hits)} channels match"
            listing = ", ".join(hits or codes[:12]) + (" ..." if not hits and len(codes) > 12 else "")
            raise InputError("channel", f"{what} {channel!r} ({'matches' if hits else 'channels'}: {listing})",
                             source)
        return hits[0]
    cands = [c for c in codes if len(c) == 16 and fnmatch.fnmatchcase(c, VEHICLE_STRUCTURE_ACCEL_X)]
    if not cands:
        listing = ", ".join(codes[:12]) + (" ..." if len(codes) > 12 else "")
        raise InputError("channel", f"no vehicle structure longitudinal acceleration channel "
                         f"({VEHICLE_STRUCTURE_ACCEL_X}) among {len(codes)} channels ({listing}); choose one with "
                         "`channel`", source)
    at_cg = [c for c in cands if c[2:8] == "VEHCCG"]
    cands = at_cg or cands
    cands = [c for c in cands if c[15] in UNFILTERED_CLASSES] or cands
    if len(cands) > 1:
        where = "at the CG" if at_cg else "and none at the CG"
        raise InputError("channel", f"several vehicle structure longitudinal acceleration channels {where}: "
                         f"{', '.join(cands)}; choose one with `channel`", source)
    return cands[0]


def _values(lines: list[str], start: int, where: str, source: str) -> np.ndarray:
    """The data lines of a channel; dropouts (NaN, NOVALUE, empty fields) are refused, never filled in."""
    values, bad = [], []
    for k, line in enumerate(lines[start:], start=start + 1):
        s = line.strip()
        if s == "":
            continue
        try:
            x = float(s)
        except ValueError:
            if s.upper() not in ("NAN", "NOVALUE", "-NAN", "NULL", "INF", "-INF"):
                raise InputError(f"{where} line {k}", f"{s[:40]!r} is not a number", source) from None
            x = math.nan
        if not math.isfinite(x):
            bad.append((len(values), k))
        values.append(x)
    if bad:
        i, k = bad[0]
        raise InputError(where, f"{len(bad)} missing or non-finite samples (dropouts; the first is sample {i + 1}, "
                         f"line {k}): they are not filled in; repair the channel or choose another with `channel`",
                         source)
    return np.array(values, dtype=float)


def channel_filter_class(code: str | None, head: dict[str, str], where: str,
                         source: str) -> tuple[str | None, int | None]:
    """(filter class letter, CFC the data already carry or None) from the channel code and header."""
    letter = code[15] if code and len(code) == 16 else None
    cfc = FILTER_CLASSES.get(letter) if letter else None
    stated = head.get("channel frequency class")
    if not _no(stated):
        value = _float(stated, f"{where}: Channel frequency class", source)
        if cfc is not None and int(value) != cfc:
            raise InputError(where, f"Channel frequency class {value:g} contradicts the filter class {letter} "
                             f"(CFC {cfc}) of {code}", source)
        if letter in UNFILTERED_CLASSES:
            raise InputError(where, f"Channel frequency class {value:g} contradicts the filter class {letter} "
                             f"(data as measured) of {code}", source)
        cfc = int(value)
    return letter, cfc


def read_iso_mme(path: str | Path, channel: str | None = None) -> Pulse:
    """Read one channel of an ISO-MME test: its folder, its ``.zip`` archive, its ``.mme`` file, or one
    ``Channel/*.NNN`` data file."""
    path = Path(path)
    source = str(path)
    if not path.exists():
        raise InputError("", "not found", source)
    single = None
    mme_rel = None
    if path.is_dir() or path.suffix.lower() == ".zip":
        tree = _Tree(path, source)
    elif path.suffix.lower() == ".mme":
        tree, mme_rel = _Tree(path.parent, source), path.name
    elif path.suffix.lower() == ".chn":
        tree = _Tree(path.parent.parent, source)
    else:
        single = path
        # a data file inside a test's Channel/ folder sees the test; elsewhere it stands alone
        inside = path.parent.name.lower() == "channel"
        tree = _Tree(path.parent.parent if inside else path.parent, source)
    mme_meta: dict[str, str] = {}
    codes: dict[str, str] = {}
    has_mme = (path.parent.name.lower() == "channel" and any(f.lower().endswith(".mme") and "/" not in f
                                                             for f in tree.files)) if single else True
    if has_mme:
        mme_rel, base, chan_files = _test_files(tree, mme_rel)
        mme_meta, _, _ = _parse_header_lines(tree.read(mme_rel).splitlines())
        if not mme_meta:
            raise InputError(tree.label(mme_rel), "not an ISO-MME test file (no 'key :value' lines)", source)
        if single is None:
            codes = _iso_channels(tree, chan_files)
    if single is None:
        code = pick_vehicle_channel(sorted(codes), channel, source)
        rel = codes[code]
        text, where = tree.read(rel), tree.label(rel)
    else:
        text, where = _read_text(single), single.name
    lines = text.splitlines()
    head, pairs, start = _parse_header_lines(lines)
    for key in _CHANNEL_KEYS:   # a key the reader uses, given twice with two values: which one is meant?
        values = {v for k, v in pairs if k.lower() == key}
        if len(values) > 1:
            raise InputError(where, f"'{key}' given twice with different values ({', '.join(sorted(values))})",
                             source)
    code = (head.get("channel code") or "").strip().upper() or None
    if single is not None and channel is not None and code is not None and not fnmatch.fnmatchcase(
            code, channel.strip().upper()):
        raise InputError("channel", f"{where} holds {code}, not {channel}", source)
    values = _values(lines, start, where, source)
    ref = head.get("reference channel")
    explicit = not _no(ref) and ref.strip().lower() != "implicit"
    for key in ("unit",) + (() if explicit else ("sampling interval", "time of first sample")):
        if _no(head.get(key)):
            raise InputError(where, f"missing '{key}' in the channel header", source)
    if "number of samples" in head and not _no(head["number of samples"]):
        declared = _float(head["number of samples"], f"{where}: Number of samples", source)
        if declared != int(declared):
            raise InputError(where, f"Number of samples must be a whole number, got {head['number of samples']!r}",
                             source)
        if int(declared) != values.size:
            raise InputError(where, f"declares {int(declared)} samples but holds {values.size}", source)
    if values.size < 3:
        raise InputError(where, f"at least 3 samples are needed, got {values.size}", source)
    time_unit = "s"
    if explicit:
        t, time_unit = _explicit_time(tree, codes, head, where, values.size, source, single is not None)
        dt = check_uniform(t, f"{source} [{where}]")
    else:
        dt = _float(head["sampling interval"], f"{where}: Sampling interval", source)
        if dt <= 0:
            raise InputError(where, f"Sampling interval must be > 0, got {dt:g}", source)
        t_first = _float(head["time of first sample"], f"{where}: Time of first sample", source)
        t = t_first + dt * np.arange(values.size)
    unit = head["unit"].strip()
    quantity, factor = parse_unit(unit, f"{where}: Unit")
    letter, cfc = channel_filter_class(code, head, where, source)
    window = None
    lo, hi = head.get("start offset interval"), head.get("end offset interval")
    if not _no(lo) and not _no(hi):
        lo_v = _float(lo, f"{where}: Start offset interval", source)
        hi_v = _float(hi, f"{where}: End offset interval", source)
        if hi_v > lo_v:
            window = (lo_v, hi_v)
    return Pulse(t=t, values=values * factor, quantity=quantity, dt=dt,
                 unit=unit, fmt="iso-mme", path=source, channel=code,
                 v0=_metadata_number(mme_meta, "velocity test object 1", "m/s", "Velocity test object 1", source),
                 mass=_metadata_number(mme_meta, "mass test object 1", "kg", "Mass test object 1", source),
                 offset_window=window, filter_class=letter, filtered_cfc=cfc,
                 metadata={**mme_meta, **{f"channel.{k}": v for k, v in head.items()}},
                 time_unit=time_unit,
                 time_field=(f"{where}: time channel {head['reference channel name'].strip()}" if explicit
                             else f"{where}: Time of first sample"))


def _explicit_time(tree: _Tree, codes: dict[str, str], head: dict[str, str], where: str, n: int, source: str,
                   single: bool) -> tuple[np.ndarray, str]:
    """Sample times from the channel's explicit reference (time) channel, in s, and its unit."""
    name = head.get("reference channel name")
    if single or _no(name):
        raise InputError(where, "Reference channel is explicit: its time channel "
                         + ("is not named (Reference channel name)" if _no(name) else
                            f"{name.strip()} is in another file; read the test folder or archive instead"), source)
    key = name.strip().upper()
    rel = codes.get(key) or next((f for f in tree.files if f.rsplit("/", 1)[-1].upper() == key), None)
    if rel is None:
        raise InputError(where, f"its explicit time channel {name.strip()!r} is not in the test", source)
    tlines = tree.read(rel).splitlines()
    thead, _, tstart = _parse_header_lines(tlines)
    t = _values(tlines, tstart, tree.label(rel), source)
    unit = (thead.get("unit") or "s").strip().lower()
    factor = {"s": 1.0, "sec": 1.0, "ms": 1e-3}.get(unit)
    if factor is None:
        raise InputError(tree.label(rel), f"time channel unit must be s or ms, got {unit!r}", source)
    if t.size != n:
        raise InputError(where, f"holds {n} samples but its time channel {name.strip()} holds {t.size}", source)
    return t * factor, "ms" if factor == 1e-3 else "s"
