"""Session recording: every channel of a session into one MCAP file (channels.py lists them),
written by a background thread, and read back — also from a file a crash cut short."""

from telesim_gui.core.recording.reader import (
    Recorded,
    Recording,
    RecordingUnreadable,
    read_recording,
)
from telesim_gui.core.recording.recorder import ChannelCounts, SessionRecorder

__all__ = ["ChannelCounts", "Recorded", "Recording", "RecordingUnreadable", "SessionRecorder", "read_recording"]
