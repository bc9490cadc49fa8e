"""The MCAP writing end of a log, in-process or in a child process.

The simulation records rows into shared memory (fwuav_mj.run_buffers) and
tells a sink which rows are new; the sink derives, encodes
(fwuav_mj.log_encode) and writes the messages. ``McapSink`` owns the MCAP
writer. ``ProcessSink`` runs a McapSink in a child process on the other core,
so that encoding and writing (about 25 % of a run's time) overlap with the
simulation. Commands travel over the child's stdin as length-prefixed
pickled (name, args) tuples, all small but the start's attachments; one child
serves the process's logs one after another.

If the parent dies (SIGKILL), the child sees the pipe close, writes what it
has been told of, flushes and closes the file without its footer: the log is
then incomplete but every flushed chunk is readable (``fwuav recover``).
"""
from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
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
        self._raw_log = {topic: ch.base.log for topic, ch in self.channels.items()}
        self.flush_s = flush_s
        self._last_flush = time.perf_counter()
        self.closed = False
        self.context = context
        self._layouts = None
        self.buffers = None

    def attach_buffers(self, buffers) -> None:
        """The run's fwuav_mj.run_buffers.RunBuffers, which batch() reads."""
        self.buffers = buffers

    def batch(self, num_rows: tuple, tf_rows: tuple, strip_samples: tuple) -> None:
        """Encode and write new rows of the buffers: num_rows and tf_rows are
        (start, stop, step) of recorder rows at the number and /tf rates,
        strip_samples (start, stop) of strip samples (fwuav_mj.log_encode)."""
        from fwuav_mj.log_encode import encode_batch, layouts_for
        if self._layouts is None:
            self._layouts = layouts_for(self.context, ("State", "Wings", "WingStrips", "Tail", "Control"))
        b, s = self.buffers, slice(*strip_samples)
        for topic, t_ns, payload in encode_batch(self.context, self._layouts, b.rows[slice(*num_rows)],
                                                 b.rows[slice(*tf_rows)], b.strip_t_s[s], b.strips[s]):
            self.messages(topic, t_ns, payload)

    def messages(self, topic: str, t_ns, payload) -> None:
        """Messages of one topic: t_ns (n,) int log times, payload (n, size) uint8 rows
        or a list of bytes."""
        # The channel's compiled core: its Python wrapper's checks would cost a
        # microsecond a message, and our payloads are always bytes.
        log = self._raw_log[topic]
        rows = payload if isinstance(payload, list) else [r.tobytes() for r in payload]
        for t, data in zip(np.asarray(t_ns).tolist(), rows):
            log(data, t, None)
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
    # Import now what the first file needs, while the parent builds its model.
    import foxglove  # noqa: F401

    import fwuav_mj.foxglove  # noqa: F401
    import fwuav_mj.log_encode  # noqa: F401
    import fwuav_mj.run_buffers  # noqa: F401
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
        elif name == "attach_buffers":
            from fwuav_mj.run_buffers import RunBuffers
            sink.attach_buffers(RunBuffers.attach(*args))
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
        try:  # a 1 MiB pipe (Linux): the start's attachments go in without waiting for the child
            import fcntl
            fcntl.fcntl(self._pipe.fileno(), 1031, 1 << 20)   # F_SETPIPE_SZ
        except (ImportError, OSError):
            pass
        self.error = None
        self.busy = False

    def alive(self) -> bool:
        return self._proc.poll() is None and self.error is None

    def send(self, name, *args):
        """Write one command. A child that has gone is noted (``error``), not
        raised: the run goes on and the log's end reports the failure."""
        if self.error is not None:
            return
        try:
            body = pickle.dumps((name, args), protocol=pickle.HIGHEST_PROTOCOL)
            self._pipe.write(len(body).to_bytes(8, "little") + body)
            self._pipe.flush()
        except (OSError, ValueError) as exc:
            self.error = exc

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

    def attach_buffers(self, buffers):
        self._w.send("attach_buffers", buffers.spec)

    def batch(self, num_rows, tf_rows, strip_samples):
        self._w.send("batch", num_rows, tf_rows, strip_samples)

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
