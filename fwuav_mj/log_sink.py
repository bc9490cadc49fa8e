"""The MCAP writing end of a log, in-process or in a child process.

The simulation encodes batches of messages with numpy (fwuav_mj.logger) and
hands them to a sink. ``McapSink`` owns the ``mcap`` Writer. ``ProcessSink``
runs a McapSink in a child process on the other core: writing MCAP in Python
costs 4-8 us a message, more than half a simulation step at 500 Hz, and it
overlaps with the simulation there. Commands travel over the child's stdin as
length-prefixed pickled (name, args) tuples.

If the parent dies (SIGKILL), the child sees the pipe close, writes what it
has received, flushes and closes the file without its footer: the log is
then incomplete but every flushed chunk is readable (``fwuav recover``).
"""
from __future__ import annotations

import pickle
import queue
import signal
import subprocess
import sys
import threading
import time

import numpy as np
from mcap.writer import CompressionType, Writer

FLUSH_S = 1.0


class McapSink:
    """Writes commands to an MCAP file; flushes at least every FLUSH_S of wall time."""

    def __init__(self, path: str, library: str, schemas: list, flush_s: float = FLUSH_S):
        """schemas: [(topic, schema_name, schema_data)], one channel per topic."""
        self._fh = open(path, "wb")
        self.writer = Writer(self._fh, compression=CompressionType.ZSTD, chunk_size=4 * 1024 * 1024)
        self.writer.start(profile="", library=library)
        self.channels = {}
        ids = {}
        for topic, name, data in schemas:
            if name not in ids:
                ids[name] = self.writer.register_schema(name=name, encoding="protobuf", data=data)
            self.channels[topic] = self.writer.register_channel(topic=topic, message_encoding="protobuf",
                                                                schema_id=ids[name])
        self.flush_s = flush_s
        self._last_flush = time.perf_counter()
        self.closed = False

    def messages(self, topic: str, t_ns, payload) -> None:
        """Messages of one topic: t_ns (n,) int log times, payload (n, size) uint8 rows
        or a list of bytes."""
        ch = self.channels[topic]
        add = self.writer.add_message
        rows = payload if isinstance(payload, list) else [r.tobytes() for r in payload]
        for t, data in zip(np.asarray(t_ns).tolist(), rows):
            add(ch, t, data, t)
        if time.perf_counter() - self._last_flush >= self.flush_s:
            self.flush()

    def transforms(self, topic: str, t_ns, frames) -> None:
        """foxglove.FrameTransforms messages from arrays.

        frames: [(parent, child, positions (n, 3), quaternions (n, 4) w-first)].
        """
        from fwuav_mj.foxglove import frame_transforms
        self.messages(topic, t_ns, frame_transforms(t_ns, frames))

    def metadata(self, name: str, data: dict) -> None:
        self.writer.add_metadata(name, data)

    def attachment(self, name: str, media_type: str, data: bytes, time_ns: int) -> None:
        self.writer.add_attachment(time_ns, 0, name, media_type, data)

    def flush(self) -> None:
        self.writer.flush()
        self._last_flush = time.perf_counter()

    def finish(self) -> None:
        if not self.closed:
            self.writer.finish()
            self._fh.close()
            self.closed = True

    def abandon(self) -> None:
        """Flush what there is and close without the footer (parent died)."""
        if not self.closed:
            self.writer.flush()
            self._fh.close()
            self.closed = True


def _read_exact(stream, n: int) -> bytes | None:
    buf = bytearray()
    while len(buf) < n:
        chunk = stream.read(n - len(buf))
        if not chunk:
            return None
        buf += chunk
    return bytes(buf)


def serve(stream) -> None:
    """Child side: read length-prefixed pickled (name, args) commands until
    'finish' (write the footer) or end of input (parent gone: abandon)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent decides when the log ends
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
            return
        else:
            getattr(sink, name)(*args)


class ProcessSink:
    """A McapSink in a child process (``python -m fwuav_mj.log_sink``), same methods."""

    def __init__(self, path: str, library: str, schemas: list, flush_s: float = FLUSH_S):
        self._proc = subprocess.Popen([sys.executable, "-m", "fwuav_mj.log_sink"], stdin=subprocess.PIPE)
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
        self.closed = False
        self._error = None
        self._send("open", str(path), library, schemas, flush_s)

    def _feed(self):
        while True:
            item = self._queue.get()
            if item is None:
                return
            try:
                body = pickle.dumps(item, protocol=pickle.HIGHEST_PROTOCOL)
                self._pipe.write(len(body).to_bytes(8, "little"))
                self._pipe.write(body)
                if item[0] == "flush":
                    self._pipe.flush()
            except (OSError, ValueError) as exc:   # the child has gone
                self._error = exc
                return

    def _send(self, name, *args):
        self._queue.put((name, args))

    def messages(self, topic, t_ns, payload):
        self._send("messages", topic, np.asarray(t_ns), payload)

    def transforms(self, topic, t_ns, frames):
        self._send("transforms", topic, np.asarray(t_ns), frames)

    def metadata(self, name, data):
        self._send("metadata", name, data)

    def attachment(self, name, media_type, data, time_ns):
        self._send("attachment", name, media_type, data, time_ns)

    def flush(self):
        self._send("flush")

    def finish(self, timeout_s: float = 300.0):
        if self.closed:
            return
        self._send("finish")
        self._queue.put(None)
        self._feeder.join(timeout_s)
        self._pipe.close()
        self._proc.wait(timeout_s)
        self.closed = True
        if self._proc.returncode != 0:
            raise RuntimeError(f"log writer process failed (exit {self._proc.returncode})")


if __name__ == "__main__":
    serve(sys.stdin.buffer)
