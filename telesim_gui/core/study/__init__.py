"""Study mode: protocol, participants, the event journal, metrics, exports and analysis (no Qt)."""
