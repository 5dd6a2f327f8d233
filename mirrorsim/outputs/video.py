"""Browser-playable H.264 video from RGB frames, through the ffmpeg that imageio-ffmpeg carries.

Every video is H.264 in yuv420p with even dimensions and the index at the front of the file
(``+faststart``), which is what browsers' ``<video>`` elements play; the file appears atomically
(written beside its final name, then moved).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np


def even(n: int) -> int:
    """``n`` rounded down to an even number (yuv420p halves both dimensions)."""
    return n - n % 2


def write_mp4(path: Path, frames: Iterable[np.ndarray], fps: float, crf: int = 23) -> Path:
    """Encode ``frames`` (``(height, width, 3)`` uint8 arrays of one size) as ``path``.

    Args:
        path: the ``.mp4`` to write.
        frames: the frames in order; odd dimensions are cropped by one pixel.
        fps: frames per second of the video.
        crf: x264's constant rate factor (lower: better and larger).

    Returns:
        ``path``.

    Raises:
        ValueError: when there are no frames, or they change size.
    """
    import imageio_ffmpeg

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.mp4")
    writer = None
    size = None
    try:
        for frame in frames:
            frame = np.asarray(frame)
            h, w = even(frame.shape[0]), even(frame.shape[1])
            if writer is None:
                size = (w, h)
                writer = imageio_ffmpeg.write_frames(
                    str(tmp),
                    size,
                    fps=fps,
                    codec="libx264",
                    pix_fmt_in="rgb24",
                    pix_fmt_out="yuv420p",
                    macro_block_size=1,  # the dimensions are even already: no rescaling
                    quality=None,
                    ffmpeg_log_level="error",
                    output_params=[
                        "-crf",
                        str(crf),
                        "-preset",
                        "veryfast",
                        "-movflags",
                        "+faststart",
                    ],
                )
                writer.send(None)  # start ffmpeg
            elif (w, h) != size:
                raise ValueError(f"frame of {w}x{h} in a video of {size[0]}x{size[1]}")
            writer.send(np.ascontiguousarray(frame[:h, :w, :3], dtype=np.uint8))
        if writer is None:
            raise ValueError("a video needs at least one frame")
        writer.close()
        writer = None
        os.replace(tmp, path)
    finally:
        if writer is not None:
            writer.close()
        tmp.unlink(missing_ok=True)
    return path


class TextStamp:
    """Writes lines of text onto frames, each distinct line drawn once and blended in after.

    A video's overlay changes a few characters a frame; drawing glyphs is what costs, so a line
    seen before costs a blend of its own few pixels (no copy of the frame). Uses Pillow's own
    font (no font files needed).

    Args:
        sizes: the font sizes to offer, in pixels.
    """

    def __init__(self, sizes: tuple[int, ...] = (12, 14)) -> None:
        from PIL import ImageFont

        self.fonts = {size: ImageFont.load_default(size=size) for size in sizes}
        self._lines: dict = {}

    def line(self, text: str, size: int, colour: tuple[int, int, int]) -> np.ndarray:
        """The line as a ``(height, width, 4)`` float array: RGB and opacity in [0, 1] (cached)."""
        key = (text, size, colour)
        image = self._lines.get(key)
        if image is None:
            from PIL import Image, ImageDraw

            font = self.fonts[size]
            box = font.getbbox(text or " ")
            drawn = Image.new("RGBA", (box[2] + 2, box[3] + 2), (*colour, 0))
            ImageDraw.Draw(drawn).text((0, 0), text, fill=(*colour, 255), font=font)
            image = np.asarray(drawn, dtype=np.float32) / 255.0
            self._lines[key] = image
        return image

    def stamp(self, frame: np.ndarray, lines) -> np.ndarray:
        """Write each ``((x, y), text, size, colour)`` of ``lines`` on ``frame`` (a writable
        ``(height, width, 3)`` uint8 array, changed in place and returned); a line is cut
        where it leaves the frame."""
        height, width = frame.shape[:2]
        for (x, y), text, size, colour in lines:
            label = self.line(text, size, colour)
            h, w = min(label.shape[0], height - y), min(label.shape[1], width - x)
            if h <= 0 or w <= 0:
                continue
            label = label[:h, :w]
            alpha = label[:, :, 3:]
            region = frame[y : y + h, x : x + w]
            region[:] = (region * (1 - alpha) + 255 * label[:, :, :3] * alpha).astype(np.uint8)
        return frame


def probe(path: Path) -> dict[str, str]:
    """The first video stream's codec, pixel format, size and frame count, from ffmpeg's own
    reading of ``path`` (for tests and checks: ``{"codec": "h264", "pix_fmt": "yuv420p", ...}``)."""
    import re
    import subprocess

    import imageio_ffmpeg

    out = subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-hide_banner",
            "-i",
            str(path),
            "-map",
            "0:v:0",
            "-f",
            "null",
            "-",
        ],
        capture_output=True,
        text=True,
        check=False,
    ).stderr
    stream = re.search(r"Video: (\w+)[^,]*, (\w+)[^,]*, (\d+)x(\d+)", out)
    frames = re.findall(r"frame=\s*(\d+)", out)
    if stream is None:
        raise ValueError(f"{path} holds no video stream")
    return {
        "codec": stream.group(1),
        "pix_fmt": stream.group(2),
        "width": stream.group(3),
        "height": stream.group(4),
        "frames": frames[-1] if frames else "0",
    }
