"""Reading MCAP files that a crash, a full disk or a bad copy left damaged: every complete
message is recovered, and what was lost is said.

The fast path is the file's own index (its summary), with every chunk's CRC checked.
When there is no summary (a recording that was never finalized), the file ends early
(truncated), or a chunk fails its CRC, the file is read again from its start record by
record: a chunk that fails its CRC is skipped whole, a truncated tail ends the read,
and `Recovery` counts both.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rascal_nav.errors import BadFile


@dataclass
class Recovery:
    """What a damaged file lost: chunks skipped for a bad CRC, and the truncated tail."""

    path: Path
    bad_chunks: int = 0
    truncated_at: int | None = None
    unfinalized: bool = False
    reasons: list = field(default_factory=list)

    @property
    def damaged(self) -> bool:
        return bool(self.bad_chunks or self.truncated_at is not None or self.unfinalized)

    def describe(self) -> str:
        parts = []
        if self.unfinalized:
            parts.append("never finalized (no summary)")
        if self.bad_chunks:
            parts.append(
                f"{self.bad_chunks} chunk(s) failed their CRC or decompression and were skipped"
            )
        if self.truncated_at is not None:
            parts.append(f"truncated: nothing after byte {self.truncated_at} could be read")
        return f"{self.path}: " + "; ".join(parts) if parts else f"{self.path}: intact"

    def as_dict(self) -> dict:
        return {
            "damaged": self.damaged, "unfinalized": self.unfinalized,
            "bad_chunks": self.bad_chunks, "truncated_at_byte": self.truncated_at,
            "reasons": self.reasons,
        }  # fmt: skip


@dataclass
class McapContents:
    """The messages (schema, channel, message) of the chosen topics, in the file's order,
    with its metadata and attachments."""

    messages: list
    metadata: dict
    attachments: list
    recovery: Recovery


def read(path, topics=None, *, attachments: bool = False) -> McapContents:
    """Every complete message on `topics` (None: all) of an MCAP file."""
    path = Path(path)
    if not path.exists():
        raise BadFile(f"{path}: no such file")
    try:
        return _indexed(path, topics, attachments)
    except Exception as e:  # noqa: BLE001 - any failure of the index: read it record by record
        first = f"{type(e).__name__}: {e}"
    return _streamed(path, topics, attachments, first)


def _indexed(path: Path, topics, attachments: bool) -> McapContents:
    from mcap.reader import SeekingReader

    with path.open("rb") as f:
        reader = SeekingReader(f, validate_crcs=True)
        if reader.get_summary() is None:
            raise ValueError("no summary")
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        found = list(reader.iter_attachments()) if attachments else []
        messages = list(reader.iter_messages(topics=topics, log_time_order=False))
    return McapContents(messages, metadata, found, Recovery(path))


def _streamed(path: Path, topics, attachments: bool, why: str) -> McapContents:
    from mcap.records import Attachment, Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader, breakup_chunk

    recovery = Recovery(path, unfinalized=True, reasons=[why])
    schemas, channels, messages, metadata, found = {}, {}, [], {}, []
    wanted = None if topics is None else set(topics)
    finalized = False

    def take(record) -> None:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None or (wanted is not None and channel.topic not in wanted):
                return
            messages.append((schemas.get(channel.schema_id), channel, record))

    with path.open("rb") as f:
        stream = StreamReader(f, emit_chunks=True)
        try:
            for record in stream.records:
                if isinstance(record, Chunk):
                    try:
                        inner = breakup_chunk(record, validate_crc=True)
                    except Exception as e:  # noqa: BLE001 - a CRC or decompression failure
                        recovery.bad_chunks += 1
                        recovery.reasons.append(f"chunk at {record.message_start_time} ns: {e}")
                        continue
                    for r in inner:
                        take(r)
                elif isinstance(record, Metadata):
                    metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Attachment):
                    if attachments:
                        found.append(record)
                elif isinstance(record, DataEnd | Footer):
                    finalized = True
                else:
                    take(record)
        except Exception as e:  # noqa: BLE001 - any decoding failure is where the tail ends
            recovery.truncated_at = f.tell()
            recovery.reasons.append(f"{type(e).__name__}: {e}")
    recovery.unfinalized = not finalized
    if not messages and not metadata:
        raise BadFile(f"{path}: not a readable MCAP file ({why})")
    return McapContents(messages, metadata, found, recovery)
