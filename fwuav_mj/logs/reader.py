"""Read fwuav-mj MCAP logs into numpy, check them, and recover killed ones.

``load(path)`` returns a :class:`Run`: per topic, the time in seconds and one
numpy array per message field, plus the run's metadata, its summary and its
attachments. One pass of the ``mcap`` stream reader reads complete files and
files whose end is missing alike (a run killed with SIGKILL): every complete
chunk is read; ``Run.complete`` says whether the footer was there.
``recover(src, dst)`` rewrites such a file as a valid indexed MCAP.
"""
from __future__ import annotations

import csv
import json
import struct
from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Chunk, Footer, McapRecord, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap_protobuf.decoder import DecoderFactory

from fwuav_mj.errors import InputError

REQUIRED_TOPICS = ("/state",)


@dataclass
class Topic:
    """One topic's samples: t_s (n,) and fields {name: (n,) or (n, k) array}."""
    name: str
    t_s: np.ndarray
    fields: dict

    def __getitem__(self, key: str) -> np.ndarray:
        return self.fields[key]

    def __len__(self) -> int:
        return self.t_s.size

    def __repr__(self) -> str:
        span = f", {self.t_s[0]:.3f}..{self.t_s[-1]:.3f} s" if len(self) else ""
        return f"Topic({self.name!r}, {len(self)} messages{span}, fields: {', '.join(self.fields)})"


@dataclass
class Run:
    """A loaded log. ``run["/state"]["airspeed_mps"]`` is an (n,) array."""
    path: Path
    complete: bool
    topics: dict
    metadata: dict
    attachments: dict = field(default_factory=dict)
    end_error: str | None = None

    def __getitem__(self, topic: str) -> Topic:
        return self.topics[topic]

    def __repr__(self) -> str:
        counts = ", ".join(f"{name} {len(t)}" for name, t in self.topics.items())
        state = self.topics.get("/state")
        duration = f"{state.t_s[-1] - state.t_s[0]:.3f} s" if state is not None and len(state) else "no samples"
        return (f"Run({self.path.name!r}, status {self.status!r}, {'complete' if self.complete else 'INCOMPLETE'}, "
                f"{duration}; messages: {counts})")

    @property
    def start(self) -> dict:
        return self.metadata.get("run_start", {})

    @property
    def end(self) -> dict | None:
        return self.metadata.get("run_end")

    @property
    def status(self) -> str:
        """ok / diverged / ground / interrupted / error, or 'incomplete' without an end record."""
        if self.end is None:
            return "incomplete"
        return self.end.get("status", "unknown")

    @property
    def summary(self) -> dict | None:
        return json.loads(self.end["summary"]) if self.end and self.end.get("summary") else None

    @property
    def config(self) -> dict:
        return json.loads(self.start.get("config", "{}"))

    def to_npz(self, path: str | Path) -> Path:
        """The numeric topics in one .npz: keys '<topic>/<field>' and '<topic>/t_s'."""
        arrays = {}
        for name, topic in self.topics.items():
            if name in ("/tf", "/scene"):
                continue   # Foxglove messages, not numbers
            key = name.strip("/")
            arrays[f"{key}/t_s"] = topic.t_s
            for f, a in topic.fields.items():
                arrays[f"{key}/{f}"] = a
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("wb") as fh:   # a file object: numpy would add .npz to a name without it
            np.savez_compressed(fh, **arrays)
        return path

    def to_csv(self, directory: str | Path) -> list[Path]:
        """One CSV per numeric topic (arrays spread over columns field[i])."""
        out_dir = Path(directory)
        out_dir.mkdir(parents=True, exist_ok=True)
        paths = []
        for name, topic in self.topics.items():
            if not topic.fields or name in ("/tf", "/scene"):
                continue
            header, cols = ["t_s"], [topic.t_s[:, None]]
            for f, a in topic.fields.items():
                a2 = a.reshape(len(topic), -1)
                header += [f] if a2.shape[1] == 1 and a.ndim == 1 else [f"{f}[{i}]" for i in range(a2.shape[1])]
                cols.append(a2)
            table = np.hstack(cols) if cols else np.zeros((0, 0))
            p = out_dir / (name.strip("/").replace("/", "_") + ".csv")
            with p.open("w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(header)
                for row in table:
                    w.writerow([f"{x:.17g}" for x in row])
            paths.append(p)
        return paths


MAGIC = b"\x89MCAP0\r\n"


def read_records(path: str | Path, skip_damaged: bool = False) -> Iterator[McapRecord | tuple[str, str | None]]:
    """Yield the MCAP records of ``path`` in file order (chunks opened), and
    finally ('end', error) with None if the footer was reached or a one-line
    reason where the file stops early.

    A chunk whose bytes are damaged (its LZ4 data or CRC) is an InputError
    naming its place, or with ``skip_damaged`` a ('damaged', reason) item in
    its stead, the reading going on with the next chunk.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"log: {str(path)!r} is a directory, not a log file")
    if not path.exists():
        raise InputError(f"log: no such file {str(path)!r}")
    if not path.is_file():
        raise InputError(f"log: {str(path)!r} is not a regular file")
    size = path.stat().st_size
    if size == 0:
        raise InputError(f"log {path.name}: the file is empty")
    with path.open("rb") as fh:
        head = fh.read(8)
        if head != MAGIC:
            if MAGIC.startswith(head):
                raise InputError(f"log {path.name}: truncated after {size} bytes, inside the MCAP magic")
            raise InputError(f"log {path.name}: not an MCAP file (bad magic)")
        fh.seek(0)
        reader = StreamReader(fh, emit_chunks=True)
        error = "the file ends before its footer (the run was killed or the file truncated)"
        record_end = 8
        try:
            for record in reader.records:
                record_end = fh.tell()
                if isinstance(record, Chunk):
                    yield from _chunk_records(path, record, record_end, skip_damaged)
                    continue
                yield record
                if isinstance(record, Footer):
                    error = None
        except InputError:
            raise
        except (McapError, EOFError, ValueError, OSError, struct.error) as exc:  # truncated record or chunk
            # Cut exactly after a whole record, the reader fails on the next
            # opcode: that is a missing footer, not a broken record.
            if record_end != size:
                error = (f"the file stops inside a record ({type(exc).__name__}); "
                         "the run was killed or the file truncated")
        yield ("end", error)


def _chunk_records(path: Path, chunk: Chunk, end_byte: int, skip_damaged: bool) -> Iterator:
    try:
        records = breakup_chunk(chunk, validate_crc=True)
    except Exception as exc:   # lz4/zstd decompression, CRC or a broken inner record: the chunk is damaged
        reason = f"the chunk ending at byte {end_byte} is damaged ({type(exc).__name__}: {exc})".rstrip(": ")
        if not skip_damaged:
            raise InputError(f"log {path.name}: {reason}; `fwuav recover` keeps every good chunk") from None
        yield ("damaged", reason)
        return
    yield from records


def load(path: str | Path, topics: Collection[str] | None = None) -> Run:
    """Load an fwuav-mj log (see module docstring). topics: only these."""
    path = Path(path)
    schemas, channels, metadata, attachments = {}, {}, {}, {}
    samples: dict[int, list] = {}
    decoders = {}
    factory = DecoderFactory()
    end_error = None
    n_records = 0
    for rec in read_records(path):
        n_records += 1
        if isinstance(rec, tuple):
            end_error = rec[1]
        elif isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            ch = channels.get(rec.channel_id)
            if ch is None or (topics is not None and ch.topic not in topics):
                continue
            samples.setdefault(rec.channel_id, []).append((rec.log_time, rec.data))
        elif isinstance(rec, Metadata):
            metadata[rec.name] = dict(rec.metadata)
        elif isinstance(rec, Attachment):
            attachments[rec.name] = rec.data
    if "run_start" not in metadata:
        if end_error is not None and not channels:
            raise InputError(f"log {path.name}: truncated before its start metadata ({end_error})")
        raise InputError(f"log {path.name}: not an fwuav-mj log (no run_start metadata)")
    # A complete log without /state is broken unless its run ended in error
    # before the first sample; a run killed before its first flush has its
    # start metadata and nothing else.
    ended = metadata.get("run_end", {}).get("status")
    if end_error is None and ended in (None, "ok") and not any(c.topic in REQUIRED_TOPICS
                                                               for c in channels.values()):
        raise InputError(f"log {path.name}: not an fwuav-mj log (no /state topic)")
    out_topics = {}
    for cid, rows in samples.items():
        ch = channels[cid]
        if cid not in decoders:
            decoders[cid] = factory.decoder_for(ch.message_encoding, schemas.get(ch.schema_id))
        decode = decoders[cid]
        t = np.array([r[0] for r in rows], dtype=np.int64) / 1e9
        if ch.topic in ("/tf", "/scene"):
            out_topics[ch.topic] = Topic(ch.topic, t, {"messages": [decode(r[1]) for r in rows]})
            continue
        decoded = [decode(r[1]) for r in rows]
        names = [f.name for f in decoded[0].DESCRIPTOR.fields] if decoded else []
        fields = {}
        for name in names:
            values = [getattr(m, name) for m in decoded]
            if decoded[0].DESCRIPTOR.fields_by_name[name].is_repeated:
                fields[name] = np.array([list(v) for v in values], dtype=float)
            else:
                fields[name] = np.array(values, dtype=float)
        fields.pop("t_s", None)
        out_topics[ch.topic] = Topic(ch.topic, t, fields)
    return Run(path, end_error is None, out_topics, metadata, attachments, end_error)


def transforms(run: Run, child: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t_s, translation (n, 3), quaternion (n, 4) MuJoCo w-first) of one /tf child frame."""
    topic = run["/tf"]
    t, pos, quat = [], [], []
    for ts, msg in zip(topic.t_s, topic["messages"]):
        for tr in msg.transforms:
            if tr.child_frame_id == child:
                t.append(ts)
                pos.append((tr.translation.x, tr.translation.y, tr.translation.z))
                quat.append((tr.rotation.w, tr.rotation.x, tr.rotation.y, tr.rotation.z))
    return np.array(t), np.array(pos), np.array(quat)


def recover(src: str | Path, dst: str | Path) -> dict:
    """Rewrite the readable part of ``src`` as a valid, indexed MCAP at ``dst``.

    Every readable record is kept (schemas, channels, messages, metadata,
    attachments); a damaged chunk is dropped and counted (damaged_chunks). A log without its run_end gets one with status
    'incomplete', so that the recovered file says how the run ended.
    Returns counts of what was kept.
    """
    from mcap.writer import CompressionType, Writer

    src, dst = Path(src), Path(dst)
    if src.resolve() == dst.resolve():
        raise InputError("recover: OUT must be a different file from IN")
    kept = dict(messages=0, metadata=0, attachments=0)
    end_error = None
    had_end = False
    records = list(read_records(src, skip_damaged=True))
    if not any(isinstance(r, Metadata) and r.name == "run_start" for r in records):
        end = next((r[1] for r in records if isinstance(r, tuple) and r[0] == "end"), None)
        if end is not None and not any(isinstance(r, Channel) for r in records):
            raise InputError(f"log {src.name}: truncated before its start metadata ({end})")
        raise InputError(f"log {src.name}: not an fwuav-mj log (no run_start metadata)")
    damaged = [r[1] for r in records if isinstance(r, tuple) and r[0] == "damaged"]
    dst.parent.mkdir(parents=True, exist_ok=True)
    with dst.open("wb") as fh:
        w = Writer(fh, compression=CompressionType.ZSTD)
        w.start(profile="", library="fwuav-mj recover")
        schema_ids, channel_ids = {}, {}
        last_t = 0
        # Schemas and channels first, from wherever they are (a complete file
        # repeats them in its summary), so that messages after a damaged first
        # chunk keep their channels.
        for rec in records:
            if isinstance(rec, Schema) and rec.id not in schema_ids:
                schema_ids[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
        for rec in records:
            if isinstance(rec, Channel) and rec.id not in channel_ids:
                channel_ids[rec.id] = w.register_channel(rec.topic, rec.message_encoding,
                                                         schema_ids.get(rec.schema_id, 0), dict(rec.metadata))
        for rec in records:
            if isinstance(rec, tuple):
                if rec[0] == "end":
                    end_error = rec[1]
            elif isinstance(rec, Message) and rec.channel_id in channel_ids:
                w.add_message(channel_ids[rec.channel_id], rec.log_time, rec.data, rec.publish_time, rec.sequence)
                kept["messages"] += 1
                last_t = max(last_t, rec.log_time)
            elif isinstance(rec, Metadata):
                w.add_metadata(rec.name, dict(rec.metadata))
                kept["metadata"] += 1
                had_end |= rec.name == "run_end"
            elif isinstance(rec, Attachment):
                w.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
                kept["attachments"] += 1
        if damaged:
            w.add_metadata("recovered", dict(damaged_chunks=str(len(damaged)), first_damage=damaged[0]))
        if not had_end:
            w.add_metadata("run_end", dict(status="incomplete", message=(
                f"recovered by fwuav recover: {end_error or 'no end record'}; last message at "
                f"t = {last_t / 1e9:.3f} s"), summary=""))
        w.finish()
    kept["was_complete"] = end_error is None and not damaged
    kept["damaged_chunks"] = len(damaged)
    return kept
