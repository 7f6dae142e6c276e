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

The names below load on first use (PEP 562): `import dlomimic.recording` needs no h5py; the first
`Demonstration` loads it.
"""
_LAZY = {
    "Demonstration": "demonstration",
    "DemonstrationWriter": "writer",
    "DemonstrationError": "schema",
    "DemonstrationRecoveredWarning": "schema",
    "RecoveryReport": "schema",
    "ArmStreams": "schema",
    "CameraStreams": "schema",
    "SimStreams": "schema",
    "SimStateStreams": "schema",
    "SCHEMA_VERSION": "schema",
    "STREAMS": "schema",
    "ARM_DATASETS": "schema",
    "check_target": "files",
    "partial_path_for": "files",
    "close_unfinished_recordings": "files",
    "inspect_recording": "inspection",
    "RecordingSummary": "inspection",
}

__all__ = list(_LAZY)


def __getattr__(name: str):
    import importlib

    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'dlomimic.recording' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
