"""MCAP logs of free flights (docs/logs.md): the writer (FlightLogger, its
writer process and shared rows, the encoding and schema, Foxglove messages),
the reader and the replay. ``fwuav_mj.logs.load(path)`` reads a log into
numpy arrays."""
from fwuav_mj.logs.reader import Run, Topic, load, read_records, recover, transforms

__all__ = ["Run", "Topic", "load", "read_records", "recover", "transforms"]
