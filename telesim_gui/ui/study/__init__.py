"""Study mode in the window: the Study dock, its dialogs and the analysis window.

The study itself (protocol, journal, session, metrics, exports, analysis) is Qt-free and lives in
telesim_gui/core/study/; everything here observes it and calls its methods.
"""
