"""One analysis run off the GUI thread: reading the study files and drawing the figures takes
seconds, and the window (with its E-stop) must keep answering meanwhile. The figures use
matplotlib's object API only (core/study/analysis/figures.py), which is safe on a worker thread.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from PySide6.QtCore import QObject, QThreadPool, Signal

from telesim_gui.core.study.analysis.run import run_analysis
from telesim_gui.core.study.metrics import SourceChoice


class AnalysisJob(QObject):
    finished = Signal(object)  # the AnalysisResult, delivered on the GUI thread
    failed = Signal(str)  # every line to show the user

    def __init__(self, inputs: Sequence[Path], out_dir: Path, source: SourceChoice = "manual",
                 parent: QObject | None = None):
        super().__init__(parent)
        self.inputs, self.out_dir, self.source = list(inputs), Path(out_dir), source

    def start(self, pool: QThreadPool) -> None:
        pool.start(self._run)

    def _run(self) -> None:
        try:
            result = run_analysis(self.inputs, self.out_dir, self.source)
        except (ValueError, OSError) as exc:  # StudyFileError is a ValueError: unreadable input
            self.failed.emit(str(exc))
            return
        except Exception as exc:  # noqa: BLE001 - a worker must report, never die silently
            self.failed.emit(f"the analysis failed: {type(exc).__name__}: {exc}")
            return
        self.finished.emit(result)
