"""Recordings: the demonstration file and what reads, writes and summarises it.

- `schema`: the file layout (streams, shapes, the typed stream groups, `DemonstrationError`);
- `demonstration`: the `Demonstration` type (`load`, `save`, `from_arrays`);
- `reader`: reading a file, and recovering an interrupted or damaged recording;
- `writer`: `DemonstrationWriter`, the incremental crash-safe recorder;
- `files`: the target checks, the temporary name, the move into place, the unfinished recordings;
- `inspection`: `inspect_recording`, what a recording holds in a few lines;
- `execution`: an execution recording's extra groups (`write_execution_extras`, `read_execution`);
- `state`: the simulator state at 25 Hz (`sim_state/`) for re-rendering;
- `write_errors`: what a failed write raises (a full disk, a lost device).

Importing the package loads h5py (the schema creates datasets); the command line imports it when a
command reads or writes a recording.
"""
from .demonstration import Demonstration
from .files import check_target, close_unfinished_recordings, partial_path_for
from .inspection import RecordingSummary, inspect_recording
from .schema import (ARM_DATASETS, SCHEMA_VERSION, STREAMS, ArmStreams, CameraStreams, DemonstrationError,
                     DemonstrationRecoveredWarning, RecoveryReport, SimStateStreams, SimStreams)
from .writer import DemonstrationWriter

__all__ = [
    "Demonstration",
    "DemonstrationWriter",
    "DemonstrationError",
    "DemonstrationRecoveredWarning",
    "RecoveryReport",
    "ArmStreams",
    "CameraStreams",
    "SimStreams",
    "SimStateStreams",
    "SCHEMA_VERSION",
    "STREAMS",
    "ARM_DATASETS",
    "check_target",
    "partial_path_for",
    "close_unfinished_recordings",
    "inspect_recording",
    "RecordingSummary",
]
