"""MJPEG AVI files read through their own idx1 index, one JPEG per indexed chunk.

FFmpeg's AVI demuxer numbers the packets it finds: after a damaged stretch it resynchronises on the
next chunk header, and everything after is numbered too low. Reading the index keeps every frame's
true number, and a damaged JPEG is one frame that does not decode.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

MJPEG_CODECS = {b"MJPG", b"mjpg"}


def avi_mjpeg_index(path: Path) -> list[tuple[int, int, bytes]] | None:
    """(file offset of the chunk header, data size, chunk id) of each video frame of an MJPEG AVI, in order,
    from its idx1 index; None when ``path`` is not an MJPEG AVI with an intact index in a single
    RIFF chunk (a cut file, an OpenDML file over 1 GB, another codec: FFmpeg reads those)."""
    if path.suffix.lower() != ".avi":
        return None
    try:
        with open(path, "rb") as f:
            head = f.read(12)
            if head[:4] != b"RIFF" or head[8:12] != b"AVI ":
                return None
            top = {kind or cid: (offset, size) for cid, offset, size, kind in _chunks(f, 12, f.seek(0, 2))}
            if b"RIFF" in top or not {b"hdrl", b"movi", b"idx1"} <= top.keys():
                return None  # no index (a cut file), or OpenDML (AVIX parts the idx1 does not cover)
            stream = _mjpeg_stream(f, *top[b"hdrl"])
            if stream is None:
                return None
            f.seek(top[b"idx1"][0])
            entries = np.frombuffer(f.read(top[b"idx1"][1] // 16 * 16), dtype=[
                ("id", "S4"), ("flags", "<u4"), ("offset", "<u4"), ("size", "<u4")])
            entries = entries[np.isin(entries["id"], [stream + b"dc", stream + b"db"])]
            if not len(entries):
                return None
            movi = top[b"movi"][0] - 4  # offsets count from the list type 'movi', or from the file start
            base = movi if _chunk_id_at(f, movi + int(entries["offset"][0])) == entries["id"][0] else 0
    except OSError:
        return None
    return [(base + int(o), int(n), bytes(c)) for o, n, c in zip(entries["offset"], entries["size"], entries["id"])]


def _chunks(f, offset: int, end: int):
    """(chunk id, data offset, data size, LIST type or None) of the RIFF chunks in [offset, end)
    that fit in it; a LIST's data starts after its type."""
    while offset + 8 <= end:
        f.seek(offset)
        cid, size = f.read(4), int.from_bytes(f.read(4), "little")
        if offset + 8 + size > end:
            return
        if cid == b"LIST":
            yield cid, offset + 12, size - 4, f.read(4)
        else:
            yield cid, offset + 8, size, None
        offset += 8 + size + (size & 1)


def _mjpeg_stream(f, offset: int, size: int) -> bytes | None:
    """The chunk prefix (b"00", b"01", ...) of the first video stream in the hdrl list, when its
    codec is MJPEG; else None."""
    streams = [(o, n) for cid, o, n, kind in _chunks(f, offset, offset + size) if kind == b"strl"]
    for number, (o, n) in enumerate(streams):
        parts = {cid: (po, pn) for cid, po, pn, _ in _chunks(f, o, o + n)}
        if b"strh" not in parts or b"strf" not in parts:
            return None
        f.seek(parts[b"strh"][0])
        kind, handler = f.read(4), f.read(4)
        if kind != b"vids":
            continue
        f.seek(parts[b"strf"][0] + 16)  # BITMAPINFOHEADER.biCompression
        return b"%02d" % number if {handler, f.read(4)} & MJPEG_CODECS else None
    return None


def _chunk_id_at(f, offset: int) -> bytes:
    f.seek(offset)
    return f.read(4)


def indexed_jpeg_frames(path: Path, index, start: int, stop: int):
    """Frames [start, stop) of an MJPEG AVI, one JPEG per index entry; None for a damaged frame
    (the chunk header does not match the index, or the JPEG does not decode completely)."""
    with open(path, "rb") as f:
        for k in range(start, min(stop, len(index))):
            offset, size, chunk_id = index[k]
            f.seek(offset)
            header = f.read(8)
            data = f.read(size)
            whole = (header == chunk_id + size.to_bytes(4, "little") and len(data) == size
                     and data[:2] == b"\xff\xd8" and data.rstrip(b"\x00")[-2:] == b"\xff\xd9")
            frame = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR) if whole else None
            yield k, frame
