"""Study-level analysis: the paper's Table I, Fig. 4–6 and paired Wilcoxon tests, from exports.

Importing this package costs no plotting or statistics library: matplotlib and scipy load inside
the functions that draw and test, so the GUI can import it at start-up for free.
"""

from telesim_gui.core.study.analysis.run import AnalysisResult, analyze_study, run_analysis

__all__ = ["AnalysisResult", "analyze_study", "run_analysis"]
