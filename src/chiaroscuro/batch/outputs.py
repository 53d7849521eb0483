"""A frame's files: 8-bit PNG (the frame's sRGB image, as `chiaroscuro render` writes it), 16-bit PNG (linear
colour, clipped to [0, 1]; Pillow writes no 16-bit RGB, so the few chunks are written here with zlib), and
.npy arrays (float colour, depth, AOVs); and a frame sequence's MP4 (imageio's ffmpeg plugin).  Every file is
written atomically (files.write_atomically: a temporary file, then renamed)."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from ..files import write_atomically


def file_name(frame_name: str, aov: str, fmt: str) -> str:
    """NNNNN.color.png, NNNNN.color16.png (16-bit), NNNNN.depth.npy, ..."""
    return f"{frame_name}.{aov}16.png" if fmt == "png16" else f"{frame_name}.{aov}.{fmt}"


def output_array(frame, aov: str, fmt: str) -> np.ndarray:
    """What the file of `aov` in `fmt` holds, as an array."""
    if aov == "color":
        return frame.image_array() if fmt == "png" else frame.color
    return frame.aov(aov)


def write_output(path: Path, frame, aov: str, fmt: str) -> None:
    write_array(path, output_array(frame, aov, fmt), fmt)


def write_array(path: Path, data: np.ndarray, fmt: str) -> None:
    if fmt == "png":
        from PIL import Image

        write_atomically(path, lambda tmp: Image.fromarray(data, mode="RGBA").save(tmp, format="PNG"))
    elif fmt == "png16":
        rgba = np.round(np.clip(data, 0.0, 1.0) * 65535.0).astype(">u2")
        write_atomically(path, lambda tmp: Path(tmp).write_bytes(png16(rgba)))
    else:
        write_atomically(path, lambda tmp: np.save(tmp, data))


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def png16(rgba: np.ndarray) -> bytes:
    """A 16-bit RGBA PNG of an H×W×4 big-endian uint16 array (colour type 6, bit depth 16, gAMA 1.0: linear)."""
    height, width = rgba.shape[:2]
    rows = np.ascontiguousarray(rgba, ">u2").reshape(height, width * 4)
    raw = np.concatenate([np.zeros((height, 1), np.uint8), rows.view(np.uint8)], axis=1)  # filter 0 per row
    header = struct.pack(">IIBBBBB", width, height, 16, 6, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", header) + _chunk(b"gAMA", struct.pack(">I", 100000))
            + _chunk(b"IDAT", zlib.compress(raw.tobytes(), 6)) + _chunk(b"IEND", b""))


def write_video(path: Path, images, fps: float, quality: float) -> None:
    """An MP4 (H.264) of the PNG files `images`, in order, written atomically."""
    import imageio.v2 as imageio
    from PIL import Image

    def write(tmp):
        with imageio.get_writer(tmp, format="FFMPEG", fps=fps, quality=quality, macro_block_size=2) as writer:
            for image in images:
                writer.append_data(np.asarray(Image.open(image).convert("RGB")))

    write_atomically(path, write)
