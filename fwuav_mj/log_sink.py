"""The MCAP writing end of a log, in-process or in a child process.

The simulation encodes batches of messages with numpy (fwuav_mj.logger) and
hands them to a sink. ``McapSink`` owns the ``mcap`` Writer. ``ProcessSink``
runs a McapSink in a child process on the other core: writing MCAP in Python
costs 4-8 us a message, more than half a simulation step at 500 Hz, and it
overlaps with the simulation there. Commands travel over the child's stdin as
length-prefixed pickled (name, args) tuples; one child serves the process's
logs one after another.

If the parent dies (SIGKILL), the child sees the pipe close, writes what it
has received, flushes and closes the file without its footer: the log is
then incomplete but every flushed chunk is readable (``fwuav recover``).
"""
from __future__ import annotations

import os
import pickle
import queue
import signal
import subprocess
import sys
import threading
import time

import numpy as np

FLUSH_S = 1.0


class McapSink:
    """Writes commands to an MCAP file; flushes at least every FLUSH_S of wall time.

    The writer is Foxglove's SDK (foxglove-sdk, compiled): ~2 us a message,
    where the pure-Python mcap writer takes 4-8 us. Reading, recovery and
    validation use the mcap package. Each file has its own SDK Context, so
    its channels log to it alone.
    """

    def __init__(self, path: str, library: str, schemas: list, flush_s: float = FLUSH_S, context=None):
        """schemas: [(topic, schema_name, schema_data)], one channel per topic;
        context: a fwuav_mj.log_encode.LogContext for batch()."""
        import foxglove
        from foxglove.mcap import MCAPCompression, MCAPWriteOptions

        self._ctx = foxglove.Context()
        # LZ4: fast to write, read by Foxglove and the mcap tools.
        options = MCAPWriteOptions(compression=MCAPCompression.Lz4, chunk_size=4 * 1024 * 1024,
                                   profile="")
        self.writer = foxglove.open_mcap(path, allow_overwrite=True, context=self._ctx, writer_options=options)
        self.library = library
        self.channels = {topic: foxglove.Channel(topic, schema=foxglove.Schema(name=name, encoding="protobuf",
                                                                                data=data),
                                                 message_encoding="protobuf", context=self._ctx)
                         for topic, name, data in schemas}
        self.flush_s = flush_s
        self._last_flush = time.perf_counter()
        self.closed = False
        self.context = context
        self._layouts = None

    def batch(self, num_raw, tf_raw, strip_t_s, strips) -> None:
        """Encode and write a batch of recorder rows (fwuav_mj.log_encode)."""
        from fwuav_mj.log_encode import encode_batch, layouts_for
        if self._layouts is None:
            self._layouts = layouts_for(self.context, ("State", "Wings", "WingStrips", "Tail", "Control"))
        for topic, t_ns, payload in encode_batch(self.context, self._layouts, num_raw, tf_raw, strip_t_s, strips):
            self.messages(topic, t_ns, payload)

    def messages(self, topic: str, t_ns, payload) -> None:
        """Messages of one topic: t_ns (n,) int log times, payload (n, size) uint8 rows
        or a list of bytes."""
        log = self.channels[topic].log
        rows = payload if isinstance(payload, list) else [r.tobytes() for r in payload]
        for t, data in zip(np.asarray(t_ns).tolist(), rows):
            log(data, log_time=t)
        if time.perf_counter() - self._last_flush >= self.flush_s:
            self.flush()

    def metadata(self, name: str, data: dict) -> None:
        self.writer.write_metadata(name, {str(k): str(v) for k, v in data.items()})

    def attachment(self, name: str, media_type: str, data: bytes, time_ns: int) -> None:
        self.writer.attach(log_time=0, create_time=int(time_ns), name=name, media_type=media_type, data=data)

    def flush(self) -> None:
        self.writer.flush()
        self._last_flush = time.perf_counter()

    def finish(self) -> None:
        if not self.closed:
            self.writer.close()
            for ch in self.channels.values():
                ch.close()
            self.closed = True

    def abandon(self) -> None:
        """Flush what there is and stop without the footer (the parent died):
        the file stays as a kill leaves it, readable and recoverable."""
        if not self.closed:
            self.writer.flush()
            self.closed = True
            os._exit(0)   # no finalizers: they would write the footer


def _read_exact(stream, n: int) -> bytes | None:
    buf = bytearray()
    while len(buf) < n:
        chunk = stream.read(n - len(buf))
        if not chunk:
            return None
        buf += chunk
    return bytes(buf)


def serve(stream, ack) -> None:
    """Child side: read length-prefixed pickled (name, args) commands. 'open'
    starts a file, 'finish' ends it (footer written, one byte acknowledged on
    ``ack``); files follow one another. End of input (the parent is gone)
    abandons the open file, flushed but without its footer, and exits."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent decides when a log ends
    sink = None
    while True:
        head = _read_exact(stream, 8)
        body = None if head is None else _read_exact(stream, int.from_bytes(head, "little"))
        if body is None:
            if sink is not None:
                sink.abandon()
            return
        name, args = pickle.loads(body)
        if name == "open":
            sink = McapSink(*args)
        elif name == "finish":
            sink.finish()
            sink = None
            ack.write(b"F")
            ack.flush()
        else:
            getattr(sink, name)(*args)


class WriterProcess:
    """One child process (``python -m fwuav_mj.log_sink``) that writes this
    process's logs, one file at a time. Started once and kept (``shared()``),
    so that a run does not wait for a new interpreter to start."""

    def __init__(self):
        self._proc = subprocess.Popen([sys.executable, "-m", "fwuav_mj.log_sink"],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self._pipe = self._proc.stdin
        try:  # a 1 MiB pipe (Linux) so that a batch rarely waits for the child
            import fcntl
            fcntl.fcntl(self._pipe.fileno(), 1031, 1 << 20)   # F_SETPIPE_SZ
        except (ImportError, OSError):
            pass
        # A feeder thread does the pipe writes: a blocked write releases the
        # GIL, so the simulation goes on while the child catches up.
        self._queue: queue.Queue = queue.Queue()
        self._feeder = threading.Thread(target=self._feed, name="fwuav-log-feeder", daemon=True)
        self._feeder.start()
        self.error = None
        self.busy = False

    def alive(self) -> bool:
        return self._proc.poll() is None and self.error is None

    def _feed(self):
        while True:
            item = self._queue.get()
            try:
                body = pickle.dumps(item, protocol=pickle.HIGHEST_PROTOCOL)
                self._pipe.write(len(body).to_bytes(8, "little"))
                self._pipe.write(body)
                if item[0] in ("flush", "finish"):
                    self._pipe.flush()
            except (OSError, ValueError) as exc:   # the child has gone
                self.error = exc
                return

    def send(self, name, *args):
        self._queue.put((name, args))

    def wait_finished(self, timeout_s: float) -> None:
        """Block until the child acknowledges the end of the current file."""
        import select
        ready, _, _ = select.select([self._proc.stdout], [], [], timeout_s)
        if not ready or self._proc.stdout.read(1) != b"F":
            raise RuntimeError(f"log writer process did not finish the file (exit {self._proc.poll()})")


_SHARED: WriterProcess | None = None


def shared() -> WriterProcess:
    """The process's writer process, started on first use (or by prestart)."""
    global _SHARED
    if _SHARED is None or not _SHARED.alive():
        _SHARED = WriterProcess()
    return _SHARED


def prestart() -> None:
    """Start the writer process now, e.g. while a model is being built."""
    shared()


class ProcessSink:
    """A McapSink in the shared writer process, with the same methods."""

    def __init__(self, path: str, library: str, schemas: list, flush_s: float = FLUSH_S, context=None):
        self._w = shared()
        if self._w.busy:
            raise RuntimeError("another log is being written in this process")
        self._w.busy = True
        self.closed = False
        self._w.send("open", str(path), library, schemas, flush_s, context)

    def batch(self, num_raw, tf_raw, strip_t_s, strips):
        self._w.send("batch", num_raw, tf_raw, strip_t_s, strips)

    def messages(self, topic, t_ns, payload):
        self._w.send("messages", topic, np.asarray(t_ns), payload)

    def metadata(self, name, data):
        self._w.send("metadata", name, data)

    def attachment(self, name, media_type, data, time_ns):
        self._w.send("attachment", name, media_type, data, time_ns)

    def flush(self):
        self._w.send("flush")

    def finish(self, timeout_s: float = 300.0):
        if self.closed:
            return
        self._w.send("finish")
        try:
            self._w.wait_finished(timeout_s)
        finally:
            self._w.busy = False
            self.closed = True


if __name__ == "__main__":
    serve(sys.stdin.buffer, sys.stdout.buffer)
