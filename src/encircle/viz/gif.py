"""A GIF written frame by frame: no frame is kept after it has been written.

Pillow's multi-frame GIF writer collects every frame before writing, so long
animations would sit in memory whole. Here each frame is quantised to one fixed
palette (built from a few sample frames: no colour flicker between frames), cropped to
the rectangle that changed since the previous frame, LZW-encoded by Pillow as a
one-frame GIF, and its image block appended to the file (GIF89a, with a local colour
table per frame so no frame depends on another's palette).
"""

from __future__ import annotations

import io
import struct
from pathlib import Path

import numpy as np

__all__ = ["GifStream"]


def _blocks_end(data: bytes, i: int) -> int:
    """Index just past a chain of GIF data sub-blocks starting at ``i``."""
    while data[i] != 0:
        i += data[i] + 1
    return i + 1


def _split_single_gif(data: bytes) -> tuple[bytes, bytes]:
    """(colour table, image block) of a one-frame GIF; the image block runs from its
    descriptor (0x2C) through its LZW data, with the table moved to a local one."""
    packed = data[10]
    i = 13
    table = b""
    if packed & 0x80:
        size = 3 * 2 ** ((packed & 7) + 1)
        table = data[i : i + size]
        i += size
    while data[i] == 0x21:  # extensions: introducer, label, sub-blocks
        i = _blocks_end(data, i + 2)
    if data[i] != 0x2C:
        raise ValueError("unexpected GIF layout")
    descriptor = bytearray(data[i : i + 10])
    local = descriptor[9] & 0x80
    j = i + 10
    if local:
        size = 3 * 2 ** ((descriptor[9] & 7) + 1)
        table = data[j : j + size]
        j += size
    end = _blocks_end(data, j + 1)  # LZW minimum code size, then the sub-blocks
    bits = (len(table) // 3).bit_length() - 2
    descriptor[9] = 0x80 | (descriptor[9] & 0x40) | max(bits, 0)
    return table, bytes(descriptor) + table + data[j:end]


class GifStream:
    """Append RGB frames (H, W, 3) uint8 to a looping GIF at ``fps``.

    >>> import numpy as np, tempfile, os
    >>> frames = [np.full((4, 6, 3), v, np.uint8) for v in (0, 128, 255)]
    >>> path = os.path.join(tempfile.mkdtemp(), "a.gif")
    >>> with GifStream(path, fps=10, palette_frames=frames) as gif:
    ...     for f in frames:
    ...         gif.append(f)
    >>> from PIL import Image
    >>> Image.open(path).n_frames, Image.open(path).size
    (3, (6, 4))
    """

    def __init__(self, path: str | Path, fps: float, palette_frames, colours: int = 128):
        from PIL import Image

        self._Image = Image
        sample = np.concatenate([np.asarray(f, dtype=np.uint8) for f in palette_frames], axis=0)
        self._palette = Image.fromarray(sample, "RGB").quantize(colours, method=Image.Quantize.MEDIANCUT)
        self._delay = max(2, round(100.0 / fps))  # centiseconds; browsers clamp below 2
        self._file = open(path, "wb")  # noqa: SIM115 (frames stream into it until close())
        self._previous: np.ndarray | None = None
        self._size: tuple[int, int] | None = None
        self.frames = 0

    def _encode(self, image) -> tuple[bytes, bytes]:
        buf = io.BytesIO()
        image.save(buf, format="GIF", optimize=False)
        return _split_single_gif(buf.getvalue())

    def append(self, frame: np.ndarray) -> None:
        """Quantise, crop to the change since the last frame, and write one frame."""
        Image = self._Image
        rgb = np.ascontiguousarray(np.asarray(frame, dtype=np.uint8)[..., :3])
        indexed = Image.fromarray(rgb, "RGB").quantize(palette=self._palette, dither=Image.Dither.NONE)
        now = np.asarray(indexed)
        h, w = now.shape
        if self._previous is None:
            self._size = (w, h)
            table, _ = self._encode(indexed)
            bits = (len(table) // 3).bit_length() - 2
            self._file.write(b"GIF89a" + struct.pack("<HHBBB", w, h, 0x80 | 0x70 | bits, 0, 0) + table)
            self._file.write(b"!\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00")  # loop forever
            x0, y0, x1, y1 = 0, 0, w, h
        else:
            if (w, h) != self._size:
                raise ValueError(f"frame {self.frames}: size {w}x{h}, expected {self._size[0]}x{self._size[1]}")
            changed = now != self._previous
            rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
            if rows.size:
                x0, y0, x1, y1 = int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1
            else:
                x0, y0, x1, y1 = 0, 0, 1, 1
        crop = indexed.crop((x0, y0, x1, y1))
        _, block = self._encode(crop)
        block = block[:1] + struct.pack("<HH", x0, y0) + block[5:]
        # Graphic control extension: disposal 1 (keep), the frame delay.
        self._file.write(b"!\xf9\x04\x04" + struct.pack("<H", self._delay) + b"\x00\x00")
        self._file.write(block)
        self._previous = now
        self.frames += 1

    def close(self) -> None:
        if not self._file.closed:
            self._file.write(b";")
            self._file.close()

    def __enter__(self) -> GifStream:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
