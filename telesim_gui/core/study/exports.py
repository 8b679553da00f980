"""events.csv, sessions.csv and questionnaire.csv: written atomically, read back with one clear
line per problem (docs/study-exports.md).

Labs open these in spreadsheets and scripts, so the columns and their order are exactly
records.py's tuples; a reader finds columns by name and ignores extra ones (files may gain
columns). Every write goes to a temporary file in the same folder and replaces the target in
one step, so a crash mid-write leaves the previous file, never half of one.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from telesim_gui.core.study.metrics import PhaseMetrics, SourceChoice, phase_metrics
from telesim_gui.core.study.records import (
    CORRECTION_COLUMNS,
    EVENT_COLUMNS,
    EVENT_KINDS,
    PHASES,
    QUESTIONNAIRE_COLUMNS,
    SESSION_COLUMNS,
    Answer,
    PhaseRun,
    StudyEvent,
    effective_events,
)

EVENTS_CSV, SESSIONS_CSV, QUESTIONNAIRE_CSV = "events.csv", "sessions.csv", "questionnaire.csv"
CORRECTIONS_CSV = "corrections.csv"  # an audit for people, not read back: not one of STUDY_FILES
# The twin's help per phase (issue 17), after every column other tools already read.
ASSIST_COLUMNS = ("assisted_s", "assisted_share", "assistance")
SESSION_EXPORT_COLUMNS = (*SESSION_COLUMNS, *ASSIST_COLUMNS)
STUDY_FILES: dict[str, tuple[str, ...]] = {EVENTS_CSV: EVENT_COLUMNS, SESSIONS_CSV: SESSION_EXPORT_COLUMNS,
                                           QUESTIONNAIRE_CSV: QUESTIONNAIRE_COLUMNS}
# Columns added after a file's first release: files written before them are read as if each
# were empty (so an older export still analyzes).
ADDED_COLUMNS: dict[str, tuple[str, ...]] = {EVENTS_CSV: ("supersedes",), SESSIONS_CSV: ASSIST_COLUMNS}


class StudyFileError(ValueError):
    """Study files that cannot be read: one line per problem, each naming the file and, where
    it applies, the line and column."""

    def __init__(self, problems: Sequence[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


# ---- writing -------------------------------------------------------------------------------

@contextmanager
def atomic_writer(path: Path, binary: bool = False) -> Iterator[IO[Any]]:
    """A file handle whose content replaces `path` only once the block completes."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise _naming(exc, path) from None
    try:
        with (os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8", newline="")) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp makes the file private (0600); a study export is meant to be shared.
        os.chmod(tmp, path.stat().st_mode & 0o777 if path.exists() else 0o644)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise _naming(exc, path) from None
        raise


def _naming(exc: OSError, path: Path) -> OSError:
    """The error as the OS gave it, naming the file being written: a full disk fails in write()
    or fsync(), whose OSError names no file (and was said as "None: cannot be written")."""
    return exc if exc.filename == str(path) else OSError(exc.errno, exc.strerror, str(path))


def fmt_number(x: float | int | None, decimals: int = 6) -> str:
    """Empty for None; floats rounded to micro-units, then shortest form (0.75, not 0.750000)."""
    if x is None:
        return ""
    if isinstance(x, int):
        return str(x)
    return repr(round(float(x), decimals))


def write_csv(path: Path, columns: Sequence[str], rows: Iterable[Sequence[object]]) -> Path:
    with atomic_writer(path) as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(columns)
        writer.writerows(rows)
    return Path(path)


def event_row(e: StudyEvent) -> list[str]:
    return [str(e.event_id), e.session_id, e.participant_id, e.condition, e.robot, e.controller, e.phase,
            e.event, fmt_number(float(e.t_s)), e.wall_time, e.source, e.cube, fmt_number(e.tower_index), e.note,
            fmt_number(e.supersedes)]


def session_row(m: PhaseMetrics) -> list[str]:
    return [m.session_id, m.participant_id, m.condition, m.robot, m.controller, m.phase,
            fmt_number(m.duration_s), str(m.picks), str(m.places), str(m.drops), str(m.collapses),
            str(m.towers), fmt_number(m.placing_rate), fmt_number(m.dropping_rate),
            fmt_number(m.collapse_rate), fmt_number(m.still_in_place_rate),
            ";".join(fmt_number(t) for t in m.tower_times_s), fmt_number(m.seq),
            fmt_number(m.assisted_s), fmt_number(m.assisted_share), m.assistance]


def write_events(path: Path, events: Iterable[StudyEvent]) -> Path:
    """Effective events only: an undone, superseded or withdrawn event stays in the journal but
    not in the export; a correction is exported in the place of the event it replaced."""
    return write_csv(path, EVENT_COLUMNS, (event_row(e) for e in effective_events(events)))


def correction_rows(events: Sequence[StudyEvent]) -> list[list[str]]:
    """corrections.csv's rows: each correction beside the event it replaced, in logging order."""
    by_id = {(e.session_id, e.event_id): e for e in events}
    newer = {(e.session_id, e.supersedes): e.event_id for e in events if e.supersedes is not None}
    rows = []
    for new in (e for e in events if e.supersedes is not None and not e.undone):
        old = by_id.get((new.session_id, new.supersedes))
        was = [old.event, fmt_number(float(old.t_s)), old.cube, fmt_number(old.tower_index)] if old else [""] * 4
        rows.append([str(new.event_id), str(new.supersedes), fmt_number(newer.get((new.session_id, new.event_id))),
                     new.session_id, new.participant_id, new.condition, new.phase, new.source, *was, new.event,
                     fmt_number(float(new.t_s)), new.cube, fmt_number(new.tower_index), new.reason, new.wall_time])
    return rows


def write_sessions(path: Path, runs: Iterable[PhaseRun], events: Iterable[StudyEvent],
                   source: SourceChoice = "manual", modes: dict[tuple[str, str], str] | None = None) -> Path:
    """`modes`: (session_id, condition) → the condition's assistance mode (the protocol's)."""
    return write_csv(path, SESSION_EXPORT_COLUMNS,
                     (session_row(m) for m in phase_metrics(events, runs, source, modes)))


def write_questionnaire(path: Path, answers: Iterable[Answer]) -> Path:
    return write_csv(path, QUESTIONNAIRE_COLUMNS, ([a.participant_id, a.condition, a.item, a.value] for a in answers))


def export_study(out_dir: Path, events: Sequence[StudyEvent], runs: Sequence[PhaseRun],
                 answers: Sequence[Answer], source: SourceChoice = "manual",
                 modes: dict[tuple[str, str], str] | None = None) -> list[Path]:
    """The three study files in `out_dir`, and corrections.csv once there are corrections (they
    are never deleted, so it never goes stale); returns their paths. `modes`: as write_sessions."""
    out_dir = Path(out_dir)
    written = [write_events(out_dir / EVENTS_CSV, events),
               write_sessions(out_dir / SESSIONS_CSV, runs, events, source, modes),
               write_questionnaire(out_dir / QUESTIONNAIRE_CSV, answers)]
    corrections = correction_rows(events)
    if corrections:
        written.append(write_csv(out_dir / CORRECTIONS_CSV, CORRECTION_COLUMNS, corrections))
    return written


# ---- reading -------------------------------------------------------------------------------

@dataclass
class StudyData:
    """What the export folders hold. `sessions` are sessions.csv rows as written (their counts
    stand in for phases events.csv has no rows for); `runs` are the rows that came from a run."""

    events: list[StudyEvent] = field(default_factory=list)
    sessions: list[PhaseMetrics] = field(default_factory=list)
    answers: list[Answer] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)

    @property
    def runs(self) -> list[PhaseRun]:
        return [PhaseRun(m.session_id, m.participant_id, m.condition, m.robot, m.controller, m.phase,
                         m.duration_s, m.seq) for m in self.sessions if m.duration_s is not None]


class _BadCell(ValueError):
    def __init__(self, column: str, message: str):
        super().__init__(message)
        self.column = column


def _int(row: dict[str, str], col: str, empty_ok: bool = False, lo: int | None = None,
         hi: int | None = None) -> int | None:
    text = row[col].strip()
    if not text and empty_ok:
        return None
    try:
        value = int(text)
    except ValueError:
        raise _BadCell(col, f"{text!r} is not a whole number") from None
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise _BadCell(col, f"{value} is outside {lo}–{hi}")
    return value


def _float(row: dict[str, str], col: str, empty_ok: bool = False) -> float | None:
    text = row.get(col, "").strip()  # .get: a column added later (ADDED_COLUMNS) may be absent
    if not text and empty_ok:
        return None
    try:
        value = float(text)
    except ValueError:
        raise _BadCell(col, f"{text!r} is not a number") from None
    if not math.isfinite(value) or value < 0:
        raise _BadCell(col, f"{text!r} is not a finite, non-negative number")
    return value


def _choice(row: dict[str, str], col: str, allowed: Sequence[str]) -> str:
    if row[col] not in allowed:
        raise _BadCell(col, f"{row[col]!r} is not one of {', '.join(allowed)}")
    return row[col]


def _parse_event(r: dict[str, str]) -> StudyEvent:
    return StudyEvent(_int(r, "event_id"), r["session_id"], r["participant_id"], r["condition"], r["robot"],
                      r["controller"], _choice(r, "phase", PHASES), _choice(r, "event", EVENT_KINDS),
                      _float(r, "t_s"), r["wall_time"], _choice(r, "source", ("manual", "auto")), r["cube"],
                      _int(r, "tower_index", empty_ok=True), r["note"],
                      supersedes=_int(r, "supersedes", empty_ok=True) if "supersedes" in r else None)


def _tower_times(r: dict[str, str]) -> tuple[float, ...]:
    parts = [p for p in r["tower_times_s"].split(";") if p.strip()]
    return tuple(_float({"tower_times_s": p}, "tower_times_s") for p in parts)


def _parse_session(r: dict[str, str]) -> PhaseMetrics:
    counts = {c: _int(r, c, lo=0) for c in ("picks", "places", "drops", "collapses", "towers")}
    return PhaseMetrics(r["session_id"], r["participant_id"], r["condition"], r["robot"], r["controller"],
                        _choice(r, "phase", PHASES), **counts, tower_times_s=_tower_times(r),
                        duration_s=_float(r, "duration_s", empty_ok=True),
                        seq=_int(r, "seq", empty_ok=True, lo=1, hi=7), source="sessions.csv",
                        assistance=r.get("assistance", "").strip(), assisted_s=_float(r, "assisted_s", empty_ok=True))


def _parse_answer(r: dict[str, str]) -> Answer:
    return Answer(r["participant_id"], r["condition"], r["item"], r["value"])


PARSERS: dict[str, Callable[[dict[str, str]], object]] = {
    EVENTS_CSV: _parse_event, SESSIONS_CSV: _parse_session, QUESTIONNAIRE_CSV: _parse_answer}


def _kind_of(path: Path, header: list[str]) -> tuple[str | None, str | None]:
    """Which study file this is: by name when it has a study file's name, else by its header."""
    if path.name in STUDY_FILES:
        missing = [c for c in _required(path.name) if c not in header]
        return (None, f"missing column(s) {', '.join(missing)}") if missing else (path.name, None)
    for name in STUDY_FILES:
        if all(c in header for c in _required(name)):
            return name, None
    return None, ("not a study file: its header matches none of " + ", ".join(STUDY_FILES))


def _required(name: str) -> list[str]:
    return [c for c in STUDY_FILES[name] if c not in ADDED_COLUMNS.get(name, ())]


def read_study_file(path: Path) -> tuple[str, list]:
    """(kind, records) of one CSV; StudyFileError naming the file, line and column otherwise.
    Only the first bad row is spelled out: one corrupt file would otherwise fill the screen."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise StudyFileError([f"{path}: cannot be read ({exc.strerror})"]) from None
    try:
        text = data.decode("utf-8-sig")  # -sig: spreadsheets add a byte order mark
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise StudyFileError([f"{path} line {line}: not UTF-8 text (save it as UTF-8)"]) from None
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = next(reader, None)
        if not header:
            raise StudyFileError([f"{path}: empty, no header row"])
        kind, why = _kind_of(Path(path), header)
        if kind is None:
            raise StudyFileError([f"{path}: {why}"])
        parse, records, problems = PARSERS[kind], [], []
        for cells in reader:
            if not any(c.strip() for c in cells):
                continue  # a trailing blank line is not a record
            if len(cells) != len(header):
                problems.append(f"{path} line {reader.line_num}: {len(cells)} fields, the header has {len(header)}")
                continue
            try:
                records.append(parse(dict(zip(header, cells, strict=True))))
            except _BadCell as exc:
                problems.append(f"{path} line {reader.line_num}, column {exc.column}: {exc}")
    except csv.Error as exc:
        raise StudyFileError([f"{path} line {reader.line_num}: not valid CSV ({exc})"]) from None
    if problems:
        more = f" (and {len(problems) - 1} more bad row(s) in this file)" if len(problems) > 1 else ""
        raise StudyFileError([problems[0] + more])
    return kind, records


def find_study_files(paths: Iterable[Path]) -> list[Path]:
    """The CSV files behind PATH…: files as given, folders searched (nested per session too)
    for files named like the study files — so an analysis written inside is never read back."""
    found, problems = [], []
    for p in map(Path, paths):
        if p.is_dir():
            inside = sorted(f for f in p.rglob("*.csv") if f.name in STUDY_FILES and f.is_file())
            if not inside:
                problems.append(f"{p}: no {', '.join(STUDY_FILES)} in this folder or below")
            found.extend(inside)
        elif p.is_file():
            found.append(p)
        else:
            problems.append(f"{p}: no such file or folder")
    if problems:
        raise StudyFileError(problems)
    unique: dict[Path, Path] = {}
    for f in found:
        unique.setdefault(f.resolve(), f)
    return list(unique.values())


def _merge(records: list[tuple[Path, object]], key: Callable[[Any], tuple], what: str) -> tuple[list, list[str]]:
    """Identical rows met twice (a study folder and its per-session copies) count once; two
    different rows with one key are a conflict the user must settle, not one we guess."""
    kept: dict[tuple, tuple[Path, object]] = {}
    problems = []
    for path, rec in records:
        k = key(rec)
        if k not in kept:
            kept[k] = (path, rec)
        elif kept[k][1] != rec:
            problems.append(f"{path}: {what} {'/'.join(map(str, k))} differs from the one in {kept[k][0]}")
    return [rec for _, rec in kept.values()], problems


def read_study(paths: Iterable[Path | str]) -> StudyData:
    """Load export folders and/or study CSVs; StudyFileError lists every problem, one a line."""
    files = find_study_files(Path(p) for p in paths)
    by_kind: dict[str, list[tuple[Path, object]]] = {k: [] for k in STUDY_FILES}
    problems: list[str] = []
    for f in files:
        try:
            kind, records = read_study_file(f)
        except StudyFileError as exc:
            problems.extend(exc.problems)
            continue
        by_kind[kind].extend((f, r) for r in records)
    events, p1 = _merge(by_kind[EVENTS_CSV], lambda e: (e.session_id, e.source, e.event_id), "event")
    sessions, p2 = _merge(by_kind[SESSIONS_CSV], lambda m: m.key, "session row")
    answers, p3 = _merge(by_kind[QUESTIONNAIRE_CSV], lambda a: (a.participant_id, a.condition, a.item), "answer")
    problems += p1 + p2 + p3
    if problems:
        raise StudyFileError(problems)
    return StudyData(events, sessions, answers, files)
