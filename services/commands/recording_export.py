"""`cableroute recording export FILE --foxglove OUT.mcap`: a copy the Foxglove app opens.

Foxglove does not decode msgpack, so every recorded channel is transcoded to a JSON channel
on the same key (arrays become nested lists, NaN becomes null, other bytes base64). On top
of that, the live view's channels (the scene, the hose, S_F, O_T, the paths, the gripper,
`/tf`, the tactile image, the routing log), drawn by the same transcoder
(`services/viewer/drivers/foxglove_sink.py`) from every recorded message at its log time,
so the layout `deploy/foxglove/cableroute-layout.json` shows a recording as it shows a cell.
"""

from __future__ import annotations

import base64
import math
from pathlib import Path
from typing import Any

import msgpack
import numpy as np

from services.recorder.drivers.mcap_read import (
    Recorded,
    RecordingError,
    iter_recorded,
    read_summary,
)
from shared.errors import DecodeError

_ARRAY_KEYS = {"dtype", "shape", "data"}
_MSGPACK_ERRORS = (ValueError, TypeError, msgpack.ExtraData, msgpack.FormatError)


def jsonable(value: Any) -> Any:
    """A msgpack-decoded value as JSON-safe data (arrays as lists, NaN as None)."""
    if isinstance(value, dict):
        if set(value) == _ARRAY_KEYS and isinstance(value["data"], bytes):
            try:
                dtype = np.dtype(str(value["dtype"])).newbyteorder("<")
                array = np.frombuffer(value["data"], dtype=dtype).reshape(value["shape"])
            except (TypeError, ValueError):
                pass
            else:
                return jsonable(array.tolist())
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, bytes):
        return base64.b64encode(value).decode()
    return value


def _transcode(rec: Recorded) -> dict[str, Any]:
    try:
        data = msgpack.unpackb(rec.data, raw=False, strict_map_key=False)
    except _MSGPACK_ERRORS:
        return {"undecodable_base64": base64.b64encode(rec.data).decode()}
    converted = jsonable(data)
    return converted if isinstance(converted, dict) else {"value": converted}


def export_foxglove(source: Path, target: Path) -> dict[str, int]:
    """Write the Foxglove copy of `source` to `target`; messages written per topic."""
    import foxglove

    from services.viewer.drivers.foxglove_sink import FoxgloveViews

    if target.exists():
        raise RecordingError(f"{target}: exists; export into a new file")
    read_summary(source)  # a source that is not a finished MCAP file leaves no target behind
    ctx = foxglove.Context()  # our own: nothing else logged in this process reaches the file
    channels: dict[str, Any] = {}
    counts: dict[str, int] = {}
    writer = foxglove.open_mcap(str(target), context=ctx)
    try:
        views = FoxgloveViews(ctx)
        for rec in iter_recorded(source):
            channel = channels.get(rec.key)
            if channel is None:
                channel = foxglove.Channel(
                    rec.key,
                    schema={"type": "object", "title": rec.schema_name or rec.encoding},
                    context=ctx,
                    metadata={"zenoh_encoding": rec.encoding, "schema": rec.schema_name},
                )
                channels[rec.key] = channel
            channel.log(_transcode(rec), log_time=rec.log_time_ns)
            counts[rec.key] = counts.get(rec.key, 0) + 1
            if rec.schema_name:
                try:
                    views.add(rec.decode(), rec.log_time_ns)
                except DecodeError:
                    counts["(undecodable, no view)"] = counts.get("(undecodable, no view)", 0) + 1
    finally:
        writer.close()
    return {**counts, **views.counts}
