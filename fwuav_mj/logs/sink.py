"""The MCAP writing end of a log, in-process or in a child process.

The simulation records rows into shared memory (fwuav_mj.logs.buffers) and
tells a sink which rows are new; the sink derives, encodes
(fwuav_mj.logs.encode) and writes the messages. ``McapSink`` owns the MCAP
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
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, BinaryIO

import numpy as np

if TYPE_CHECKING:
    import foxglove

    from fwuav_mj.logs.buffers import RunBuffers
    from fwuav_mj.logs.encode import LogContext

FLUSH_S = 1.0


class McapSink:
    """Writes commands to an MCAP file; flushes at least every FLUSH_S of wall time.

    The writer is Foxglove's SDK (foxglove-sdk, compiled): ~2 us a message,
    where the pure-Python mcap writer takes 4-8 us. Reading, recovery and
    validation use the mcap package. Each file has its own SDK Context, so
    its channels log to it alone.
    """

    def __init__(self, path: str, library: str, schemas: list, flush_s: float = FLUSH_S,
                 context: LogContext | None = None):
        """schemas: [(topic, schema_name, schema_data)], one channel per topic;
        context: a fwuav_mj.logs.encode.LogContext for batch()."""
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
        self._raw_log = {topic: _raw_logger(ch) for topic, ch in self.channels.items()}
        self.flush_s = flush_s
        self._last_flush = time.perf_counter()
        self.closed = False
        self.context = context
        self._layouts = None
        self.buffers = None

    def attach_buffers(self, buffers: RunBuffers) -> None:
        """The run's fwuav_mj.logs.buffers.RunBuffers, which batch() reads."""
        self.buffers = buffers

    def batch(self, num_rows: tuple[int, int, int], tf_rows: tuple[int, int, int],
              strip_samples: tuple[int, int]) -> None:
        """Encode and write new rows of the buffers: num_rows and tf_rows are
        (start, stop, step) of recorder rows at the number and /tf rates,
        strip_samples (start, stop) of strip samples (fwuav_mj.logs.encode)."""
        from fwuav_mj.logs.encode import encode_batch, layouts_for
        if self._layouts is None:
            self._layouts = layouts_for(self.context, ("State", "Wings", "WingStrips", "Tail", "Control", "Wind"))
        b, s = self.buffers, slice(*strip_samples)
        for topic, t_ns, payload in encode_batch(self.context, self._layouts, b.rows[slice(*num_rows)],
                                                 b.rows[slice(*tf_rows)], b.strip_t_s[s], b.strips[s]):
            self.messages(topic, t_ns, payload)

    def messages(self, topic: str, t_ns: np.ndarray | list[int], payload: np.ndarray | list[bytes]) -> None:
        """Messages of one topic: t_ns (n,) int log times, payload (n, size) uint8 rows
        or a list of bytes."""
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

    def sync(self) -> None:
        """In-process writing is synchronous: nothing to wait for."""

    def finish(self) -> None:
        if not self.closed:
            self.writer.close()
            for ch in self.channels.values():
                ch.close()
            self.closed = True
            self.buffers = None

    def abandon(self, exit_code: int = 0) -> None:
        """Flush what there is and end this process without the footer (the
        parent died, or writing failed): the file stays as a kill leaves it,
        readable and recoverable."""
        try:
            self.writer.flush()
        finally:
            os._exit(exit_code)   # no finalizers: they would write the footer


def _raw_logger(channel: foxglove.Channel) -> Callable[[bytes, int, int | None], None]:
    """log(data, log_time_ns, sink_id) of a foxglove Channel: its compiled
    core when the SDK exposes it (``Channel.base``, foxglove-sdk 0.30), whose
    Python wrapper's type checks would cost a microsecond a message."""
    base = getattr(channel, "base", None)
    if base is not None and hasattr(base, "log"):
        return base.log
    return lambda data, t, _sink_id: channel.log(data, log_time=t)


def _read_exact(stream: BinaryIO, n: int) -> bytes | None:
    buf = bytearray()
    while len(buf) < n:
        chunk = stream.read(n - len(buf))
        if not chunk:
            return None
        buf += chunk
    return bytes(buf)


def serve(stream: BinaryIO, ack: BinaryIO, fd_socket: socket.socket) -> None:
    """Child side: read length-prefixed pickled (name, args) commands. 'open'
    starts a file, 'attach_buffers' maps the run's shared memory (its
    descriptor arrives on ``fd_socket``), 'finish' ends the file (footer
    written, one byte acknowledged on ``ack``); files follow one another. End
    of input (the parent is gone), or any failure here, abandons the open
    file: flushed but without its footer, so that it never looks complete."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent decides when a log ends
    # Import now what the first file needs, while the parent builds its model.
    import foxglove  # noqa: F401

    import fwuav_mj.logs.encode  # noqa: F401
    import fwuav_mj.logs.foxglove  # noqa: F401
    from fwuav_mj.logs.buffers import RunBuffers
    sink = None
    try:
        while True:
            head = _read_exact(stream, 8)
            body = None if head is None else _read_exact(stream, int.from_bytes(head, "little"))
            if body is None:
                break
            name, args = pickle.loads(body)
            if name == "open":
                sink = McapSink(*args)
            elif name == "attach_buffers":
                # The descriptor was sent before the command, so it is there
                # even if the parent has died since.
                _msg, fds, _flags, _addr = socket.recv_fds(fd_socket, 1, 1)
                sink.attach_buffers(RunBuffers.attach(*args, fds[0]))
            elif name == "sync":   # all commands before this one are done: the rows may be reused
                ack.write(b"S")
                ack.flush()
            elif name == "finish":
                sink.finish()
                sink = None
                RunBuffers.forget_large()
                ack.write(b"F")
                ack.flush()
            else:
                getattr(sink, name)(*args)
    except BaseException:
        import traceback
        traceback.print_exc()
        if sink is not None:
            sink.abandon(exit_code=1)
        raise
    if sink is not None:
        sink.abandon()


class LogWriteError(RuntimeError):
    """The log writer process ended or stopped answering before the file was finished."""


class WriterProcess:
    """One child process (``python -m fwuav_mj.logs.sink``) that writes this
    process's logs, one file at a time. Started once and kept (``shared()``),
    so that a run does not wait for a new interpreter to start. Commands go
    down its stdin; the shared memory's descriptors down a Unix socket.

    A command write blocks while the pipe is full, i.e. while the child is
    far behind (the pipe holds 1 MiB; a batch command is ~100 bytes)."""

    def __init__(self):
        self._fd_socket, child_end = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            self._proc = subprocess.Popen([sys.executable, "-m", "fwuav_mj.logs.sink", str(child_end.fileno())],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                          pass_fds=(child_end.fileno(),))
        finally:
            child_end.close()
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

    def send(self, name: str, *args: object, fd: int | None = None) -> None:
        """Write one command (and first the descriptor ``fd``, if given). A
        child that has gone is noted (``error``), not raised: the run goes on
        and the log's end reports the failure. An interrupt in the middle of
        a write may have cut the command, so the child is stopped."""
        if self.error is not None:
            return
        try:
            if fd is not None:
                socket.send_fds(self._fd_socket, [b"D"], [fd])
            body = pickle.dumps((name, args), protocol=pickle.HIGHEST_PROTOCOL)
            self._pipe.write(len(body).to_bytes(8, "little") + body)
            self._pipe.flush()
        except (OSError, ValueError) as exc:
            self.error = exc
        except BaseException as exc:
            self.stop(exc)
            raise

    def stop(self, cause: BaseException | None = None) -> None:
        """Stop the child (its open file is left without a footer); shared()
        then starts a new one."""
        self.error = self.error or cause or RuntimeError("stopped")
        if self._proc.poll() is None:
            self._proc.kill()
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass

    def exit_code(self) -> int | None:
        return self._proc.poll()

    def wait_finished(self, timeout_s: float, ack: bytes = b"F") -> None:
        """Block until the child acknowledges the end of the current file
        (or, with ack b"S", a sync)."""
        import select
        ready, _, _ = select.select([self._proc.stdout], [], [], timeout_s)
        if not ready:
            raise TimeoutError(f"no answer in {timeout_s:g} s")
        if self._proc.stdout.read(1) != ack:
            raise EOFError("the writer process has exited")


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

    @staticmethod
    def supported() -> bool:
        """The writer process needs POSIX descriptor passing (Linux, macOS)."""
        return os.name == "posix" and hasattr(socket, "send_fds")

    def __init__(self, path: str, library: str, schemas: list, flush_s: float = FLUSH_S,
                 context: LogContext | None = None):
        self._w = shared()
        if self._w.busy:
            raise RuntimeError("another log is being written in this process")
        self.path = str(path)
        self.closed = False
        self._w.send("open", self.path, library, schemas, flush_s, context)
        self._w.busy = True   # only once the file is open: finish() clears it

    def attach_buffers(self, buffers: RunBuffers) -> None:
        self._w.send("attach_buffers", buffers.spec, fd=buffers.fd)

    def batch(self, num_rows: tuple[int, int, int], tf_rows: tuple[int, int, int],
              strip_samples: tuple[int, int]) -> None:
        self._w.send("batch", num_rows, tf_rows, strip_samples)

    def messages(self, topic: str, t_ns: np.ndarray | list[int], payload: np.ndarray | list[bytes]) -> None:
        self._w.send("messages", topic, np.asarray(t_ns), payload)

    def metadata(self, name: str, data: dict) -> None:
        self._w.send("metadata", name, data)

    def attachment(self, name: str, media_type: str, data: bytes, time_ns: int) -> None:
        self._w.send("attachment", name, media_type, data, time_ns)

    def flush(self) -> None:
        self._w.send("flush")

    def sync(self, timeout_s: float = 300.0) -> None:
        """Wait until the writer has done every command sent so far (a long
        run then reuses its shared rows). A writer that has died or does not
        answer is stopped and noted; finish() reports it."""
        w = self._w
        if w.error is not None:
            return
        try:
            w.send("sync")
            w.wait_finished(timeout_s, ack=b"S")
        except BaseException as exc:   # also a second Ctrl-C: its unread ack would confuse finish()
            w.stop(exc)
            if not isinstance(exc, Exception):
                raise

    def finish(self, timeout_s: float = 300.0) -> None:
        """End the file and wait for the writer. Raises LogWriteError if the
        writer has died or does not answer (it is then stopped)."""
        if self.closed:
            return
        self.closed = True
        w = self._w
        try:
            w.send("finish")
            w.wait_finished(timeout_s)
        except BaseException as exc:
            cause = w.error or exc
            w.stop(exc)
            if isinstance(exc, Exception):
                raise LogWriteError(
                    f"log {self.path}: the writer process ended before finishing it "
                    f"(exit {w.exit_code()}; {type(cause).__name__}: {cause}); the file is incomplete: "
                    f"'fwuav recover' rewrites what was flushed") from exc
            raise
        finally:
            w.busy = False


if __name__ == "__main__":
    serve(sys.stdin.buffer, sys.stdout.buffer, socket.socket(fileno=int(sys.argv[1])))
