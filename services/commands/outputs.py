"""Files a command writes: their folders made, and checked before the work starts.

A route takes minutes; a --json or --plot that cannot be written should say so at once,
not after the route. Every problem is a ConfigError naming the path (exit code 2).
"""

from __future__ import annotations

from pathlib import Path

from shared.errors import ConfigError


def output_folder(path: str | Path) -> Path:
    """The folder `path`, made (with its parents) if it does not exist yet."""
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{folder}: cannot create the folder: {exc.strerror}") from None
    return folder


def output_file(path: str | Path) -> Path:
    """The file `path`, its folder made; ConfigError if it names a folder."""
    file = Path(path)
    if file.is_dir():
        raise ConfigError(f"{file}: is a folder; give a file name")
    output_folder(file.parent)
    return file


def picture_file(path: str | Path) -> Path:
    """`output_file`, with a suffix matplotlib can write (none: .png is added, as savefig does)."""
    from matplotlib.backend_bases import FigureCanvasBase

    file = Path(path)
    if not file.suffix:
        file = file.with_name(f"{file.name}.png")
    file = output_file(file)
    suffix = file.suffix.removeprefix(".").lower()
    formats = FigureCanvasBase.get_supported_filetypes()
    if suffix not in formats:
        raise ConfigError(
            f"{file}: cannot draw a .{suffix} picture; use one of {', '.join(sorted(formats))}"
        )
    return file


VIDEO_SUFFIXES = (".mp4",)


def video_file(path: str | Path) -> Path:
    """`output_file`, for a video: an .mp4 file (H.264 in MP4, what `recording video` writes)."""
    file = Path(path)
    if file.suffix.lower() not in VIDEO_SUFFIXES:
        raise ConfigError(f"{file}: a video file ends in {', '.join(VIDEO_SUFFIXES)}")
    return output_file(file)
