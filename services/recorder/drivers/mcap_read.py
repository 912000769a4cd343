"""Reading a recording back: messages in log-time order with their key, encoding and model."""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Attachment, Metadata
from mcap.summary import Summary
from mcap.writer import MCAP0_MAGIC

from services.recorder.drivers.mcap_file import ENCODING_METADATA, model_for_encoding
from shared.codec import decode
from shared.errors import CableRouteError, DecodeError
from shared.messages import Message


class RecordingError(CableRouteError):
    """A recording cannot be read (not MCAP, or unfinished: recover it first)."""


@dataclass(frozen=True)
class Recorded:
    """One recorded sample."""

    key: str
    encoding: str  # the Zenoh encoding it was sent with
    schema_name: str  # "" when the encoding was not ours
    publish_time_ns: int  # the sender's stamp_ns
    log_time_ns: int  # when the recorder received it
    data: bytes

    def model(self) -> type[Message] | None:
        """The message type of the sample, if its encoding is ours."""
        return model_for_encoding(self.encoding)

    def decode(self) -> Message:
        """The sample as its message; DecodeError if it is not ours or invalid."""
        model = self.model()
        if model is None:
            raise DecodeError(self.key, "<encoding>", f"not a known message: {self.encoding!r}")
        return decode(self.key, self.data, model, self.encoding)


def require_mcap(path: Path) -> None:
    """RecordingError unless `path` is a readable file that starts as an MCAP file does."""
    try:
        with path.open("rb") as f:
            start = f.read(len(MCAP0_MAGIC))
    except OSError as exc:
        raise RecordingError(f"{path}: {exc.strerror}") from None
    if start != MCAP0_MAGIC:
        what = "empty" if not start else "not an MCAP recording (no MCAP magic at its start)"
        raise RecordingError(f"{path}: {what}")


def read_summary(path: Path) -> Summary:
    """The summary of a finished recording (RecordingError if it has none)."""
    require_mcap(path)
    try:
        with path.open("rb") as f:
            summary = make_reader(f).get_summary()
    except OSError as exc:  # it opened above: the seek to a footer past its start failed
        raise RecordingError(
            f"{path}: unfinished, shorter than an MCAP footer ({exc.strerror}); run "
            "`cableroute recording recover` first"
        ) from None
    except (McapError, struct.error) as exc:  # struct.error: a record cut short
        raise RecordingError(
            f"{path}: unfinished or not MCAP ({exc}); run `cableroute recording recover` first"
        ) from None
    if summary is None:
        raise RecordingError(f"{path}: no summary; run `cableroute recording recover` first")
    return summary


def iter_recorded(path: Path, keys: Iterable[str] | None = None) -> Iterator[Recorded]:
    """The messages of a finished recording in log-time order (only `keys`, if given)."""
    read_summary(path)  # refuse an unfinished file with a clear message
    wanted = None if keys is None else list(keys)
    with path.open("rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(topics=wanted, log_time_order=True):
            yield Recorded(
                key=channel.topic,
                encoding=channel.metadata.get(ENCODING_METADATA, channel.message_encoding),
                schema_name="" if schema is None else schema.name,
                publish_time_ns=message.publish_time,
                log_time_ns=message.log_time,
                data=message.data,
            )


def read_extras(path: Path) -> tuple[list[Metadata], list[Attachment]]:
    """Every metadata record and attachment of a finished recording."""
    read_summary(path)
    with path.open("rb") as f:
        reader = make_reader(f)
        return list(reader.iter_metadata()), list(reader.iter_attachments())
