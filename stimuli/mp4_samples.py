"""One sample table for every MP4 of an item, so the video's encoded sizes do not tell conditions apart.

Padding a file to the item's size (stimuli.padding) hides its length, but not what is inside it: the
``mdat`` box header states the encoded size, and the sample size table (``stsz``, read with the first few
kilobytes of a ``+faststart`` file, and summed by ffprobe into a stream ``bit_rate``) states every frame's.
A condition with less motion encodes smaller, so a rater who fetched 4 kB of two videos could rank them
(the red-team sweep of 2026-12-21 named the larger of two files correctly in 22 of 22 preference pairs).

Here each video frame k of every file of the item is brought to one size T_k (the largest of the item's
frame k, plus room for one NAL unit) by appending an H.264 filler data NAL unit (nal_unit_type 12, ITU-T
H.264 7.3.2.7 and 7.4.1.2.3: it may follow the picture's slices and decoders discard it), and the files
are laid out again the same way (ftyp, moov, mdat; one chunk per sample, samples in decode-time order), so
the moov boxes, the mdat sizes and the files' sizes are equal, and the decoded pictures are unchanged.
The other tracks (the utterance's audio, the same in every condition) must already have equal sample
sizes. Files that do not share a structure (frame count, timing, key frames, codec configuration), or whose
video is not H.264, raise SampleLayoutError and are padded by size only (stimuli.register).

Plain Python, no Django. Box layouts: ISO/IEC 14496-12 (8.6.1.2 stts, 8.7.3 stsz, 8.7.4 stsc, 8.7.5 stco
and co64), ISO/IEC 14496-15 5.3.3.1 (avcC: lengthSizeMinusOne).
"""
import itertools
import struct
from dataclasses import dataclass, field
from fractions import Fraction

CONTAINERS = {b"moov", b"trak", b"mdia", b"minf", b"stbl", b"edts", b"dinf"}
TOP_LEVEL = {b"ftyp", b"moov", b"mdat", b"free", b"skip", b"wide"}
# Boxes of a track's sample table that must be byte-identical across the item's files.
SHARED = (b"stsd", b"stts", b"stss", b"ctts", b"sdtp", b"sgpd", b"sbgp")
FILLER_NAL_TYPE = 12


class SampleLayoutError(ValueError):
    """These files cannot share one sample table; the message says why."""


class NoVideoTrack(SampleLayoutError):
    """Audio-only MP4 (m4a): AAC frames have no filler a decoder skips, so sizes are equalised by padding only."""


@dataclass
class Box:
    kind: bytes
    payload: bytes = b""                       # a leaf's contents (after its 8-byte header)
    children: list = field(default_factory=list)

    @property
    def is_container(self) -> bool:
        return self.kind in CONTAINERS

    def find(self, kind: bytes) -> "Box | None":
        return next((c for c in self.children if c.kind == kind), None)

    def need(self, kind: bytes) -> "Box":
        found = self.find(kind)
        if found is None:
            raise SampleLayoutError(f"no {kind.decode()} box in {self.kind.decode()}")
        return found

    def to_bytes(self) -> bytes:
        body = b"".join(c.to_bytes() for c in self.children) if self.is_container else self.payload
        return struct.pack(">I4s", 8 + len(body), self.kind) + body


def parse_boxes(data: bytes, start: int = 0, end: int | None = None, top: bool = False) -> list[Box]:
    end = len(data) if end is None else end
    boxes, pos = [], start
    while pos < end:
        if pos + 8 > end:
            raise SampleLayoutError(f"a box header is cut off at byte {pos}")
        size, kind = struct.unpack(">I4s", data[pos:pos + 8])
        header = 8
        if size == 1:
            size, header = struct.unpack(">Q", data[pos + 8:pos + 16])[0], 16
        elif size == 0:
            size = end - pos
        if size < header or pos + size > end:
            raise SampleLayoutError(f"box {kind!r} at byte {pos} has size {size}")
        if top and kind not in TOP_LEVEL:
            raise SampleLayoutError(f"top-level box {kind!r} is not one this layout keeps")
        box = Box(kind)
        if kind in CONTAINERS:
            box.children = parse_boxes(data, pos + header, pos + size)
        elif kind != b"mdat":   # the samples are read through the offsets, not kept as one blob
            box.payload = data[pos + header:pos + size]
        boxes.append(box)
        pos += size
    return boxes


@dataclass
class Track:
    box: Box
    handler: bytes
    timescale: int
    samples: list          # bytes of each sample, in decode order
    durations: list        # each sample's duration in the track's timescale
    description: int       # the sample description index every sample uses
    nal_length: int = 0    # video: bytes of each NAL unit's length prefix

    def stbl(self) -> Box:
        return self.box.need(b"mdia").need(b"minf").need(b"stbl")


def _full_box(payload: bytes) -> tuple[int, bytes]:
    return payload[0], payload[4:]


def _sizes(stsz: Box) -> list[int]:
    _, body = _full_box(stsz.payload)
    size, count = struct.unpack(">II", body[:8])
    return [size] * count if size else list(struct.unpack(f">{count}I", body[8:8 + 4 * count]))


def _chunk_offsets(stbl: Box) -> list[int]:
    if (stco := stbl.find(b"stco")) is not None:
        _, body = _full_box(stco.payload)
        n, = struct.unpack(">I", body[:4])
        return list(struct.unpack(f">{n}I", body[4:4 + 4 * n]))
    _, body = _full_box(stbl.need(b"co64").payload)
    n, = struct.unpack(">I", body[:4])
    return list(struct.unpack(f">{n}Q", body[4:4 + 8 * n]))


def _durations(stts: Box) -> list[int]:
    _, body = _full_box(stts.payload)
    n, = struct.unpack(">I", body[:4])
    out = []
    for i in range(n):
        count, delta = struct.unpack(">II", body[4 + 8 * i:12 + 8 * i])
        out += [delta] * count
    return out


def _nal_length(stsd: Box) -> int:
    _, body = _full_box(stsd.payload)
    entry_kind = body[8:12]
    if entry_kind not in (b"avc1", b"avc3"):
        raise SampleLayoutError(f"video is {entry_kind.decode(errors='replace')}, not H.264 (avc1)")
    at = body.find(b"avcC", 12)
    if at < 0:
        raise SampleLayoutError("H.264 sample entry without an avcC box")
    return (body[at + 4 + 4] & 3) + 1    # avcC: version, profile, compatibility, level, lengthSizeMinusOne


def read_tracks(data: bytes) -> tuple[list[Box], list[Track]]:
    """The file's top-level boxes and its tracks with their samples read out of mdat."""
    top = parse_boxes(data, top=True)
    if [b.kind for b in top if b.kind in (b"ftyp", b"moov", b"mdat")] not in ([b"ftyp", b"moov", b"mdat"],
                                                                               [b"ftyp", b"mdat", b"moov"]):
        raise SampleLayoutError("not one ftyp, moov and mdat box")
    moov = next(b for b in top if b.kind == b"moov")
    tracks = []
    for trak in (c for c in moov.children if c.kind == b"trak"):
        mdia = trak.need(b"mdia")
        handler = mdia.need(b"hdlr").payload[8:12]
        mdhd = mdia.need(b"mdhd").payload
        timescale, = struct.unpack(">I", mdhd[12:16] if mdhd[0] == 0 else mdhd[20:24])
        stbl = mdia.need(b"minf").need(b"stbl")
        sizes, offsets = _sizes(stbl.need(b"stsz")), _chunk_offsets(stbl)
        _, body = _full_box(stbl.need(b"stsc").payload)
        n, = struct.unpack(">I", body[:4])
        runs = [struct.unpack(">III", body[4 + 12 * i:16 + 12 * i]) for i in range(n)]
        if len({run[2] for run in runs}) > 1:
            raise SampleLayoutError("a track switches sample descriptions")
        samples, k = [], 0
        for chunk, offset in enumerate(offsets, 1):
            per_chunk = next(run[1] for run in reversed(runs) if run[0] <= chunk)
            for _ in range(per_chunk):
                if k >= len(sizes):
                    break
                if offset + sizes[k] > len(data):
                    raise SampleLayoutError(f"sample {k} lies past the end of the file")
                samples.append(data[offset:offset + sizes[k]])
                offset += sizes[k]
                k += 1
        durations = _durations(stbl.need(b"stts"))
        if k != len(sizes) or len(durations) != len(sizes):
            raise SampleLayoutError("the sample tables disagree on the number of samples")
        track = Track(trak, handler, timescale, samples, durations, runs[0][2] if runs else 1)
        if handler == b"vide":
            track.nal_length = _nal_length(stbl.need(b"stsd"))
        tracks.append(track)
    if not any(t.handler == b"vide" for t in tracks):
        raise NoVideoTrack("no video track")
    return top, tracks


def filler(n: int, nal_length: int) -> bytes:
    """An H.264 filler data NAL unit of exactly ``n`` bytes with its length prefix (n >= nal_length + 2)."""
    body = bytes([FILLER_NAL_TYPE]) + b"\xff" * (n - nal_length - 2) + b"\x80"
    return len(body).to_bytes(nal_length, "big") + body


def _table(kind: bytes, entries: list, fmt: str, head: bytes = b"") -> Box:
    return Box(kind, b"\0\0\0\0" + head + struct.pack(f">I{len(entries) * fmt}", len(entries),
                                                        *[x for e in entries for x in (e if isinstance(e, tuple) else (e,))]))


def equalize(files: dict[str, bytes]) -> dict[str, bytes]:
    """The files with one sample table: each video frame k brought to one size by a filler NAL unit, laid
    out identically. Raises SampleLayoutError when their structures differ (then pad by size only)."""
    parsed = {name: read_tracks(data) for name, data in files.items()}
    (_, first), *others = parsed.values()
    shape = [(t.handler, t.timescale, t.durations) for t in first]
    if any([(t.handler, t.timescale, t.durations) for t in tracks] != shape for _, tracks in others):
        raise SampleLayoutError("the files' tracks differ in kind, frame count or timing")
    targets = []
    for i, track in enumerate(first):
        if track.handler == b"vide":
            targets.append([max(len(p[1][i].samples[k]) for p in parsed.values()) + track.nal_length + 2
                            for k in range(len(track.samples))])
        else:
            targets.append([len(s) for s in track.samples])
    for _, tracks in parsed.values():
        for track, sizes in zip(tracks, targets):
            if track.handler == b"vide":
                _set_bitrate(track, sizes)
    for _, tracks in others:
        for t, f in zip(tracks, first):
            for kind in SHARED:
                a, b = t.stbl().find(kind), f.stbl().find(kind)
                if (a is None) != (b is None) or (a is not None and a.payload != b.payload):
                    raise SampleLayoutError(f"the files' {kind.decode()} boxes differ (codec settings or key frames)")
            if t.handler != b"vide" and [len(s) for s in t.samples] != [len(s) for s in f.samples]:
                raise SampleLayoutError(f"the files' {t.handler.decode(errors='replace')} samples differ in size")
    # Decode-time order across tracks (the same in every file: their timings are equal).
    order = sorted((Fraction(dts, t.timescale), i, k) for i, t in enumerate(first)
                   for k, dts in enumerate(itertools.accumulate(t.durations, initial=0)) if k < len(t.samples))
    out = {name: _rebuild(top, tracks, targets, order) for name, (top, tracks) in parsed.items()}
    if len({head for head, _ in out.values()}) != 1:
        raise SampleLayoutError("the files' moov boxes still differ (track or movie headers)")
    return {name: head + mdat for name, (head, mdat) in out.items()}


def _set_bitrate(track: Track, sizes: list[int]) -> None:
    """The sample entry's btrt box (ISO/IEC 14496-12 8.5.2.2: bufferSizeDB, maxBitrate, avgBitrate) for the
    new sizes: as the encoder wrote it, it states each file's own bit rate."""
    stsd = track.stbl().need(b"stsd")
    at = stsd.payload.find(b"btrt")
    if at < 0:
        return
    seconds = Fraction(sum(track.durations), track.timescale)
    window, peak, total, start = track.timescale, 0, 0, 0
    ends = list(itertools.accumulate(track.durations, initial=0))
    for k, size in enumerate(sizes):   # the largest number of bits in any one second
        total += size
        while ends[k] - ends[start] >= window:
            total -= sizes[start]
            start += 1
        peak = max(peak, total)
    values = (max(sizes), 8 * peak, int(8 * sum(sizes) / seconds) if seconds else 0)
    stsd.payload = stsd.payload[:at + 4] + struct.pack(">III", *values) + stsd.payload[at + 16:]


def _rebuild(top: list[Box], tracks: list[Track], targets: list[list[int]], order: list) -> tuple[bytes, bytes]:
    """(ftyp, moov and the mdat header; the samples) of the file laid out anew."""
    for track, sizes in zip(tracks, targets):
        stbl = track.stbl()
        stbl.children = [c for c in stbl.children if c.kind not in (b"stsz", b"stsc", b"stco", b"co64")]
        stbl.children += [_table(b"stsz", sizes, "I", head=struct.pack(">I", 0)),
                          _table(b"stsc", [(1, 1, track.description)], "III"),
                          _table(b"stco", [0] * len(sizes), "I")]
    ftyp = next(b for b in top if b.kind == b"ftyp")
    moov = next(b for b in top if b.kind == b"moov")
    start = len(ftyp.to_bytes()) + len(moov.to_bytes()) + 8
    offsets: list[list[int]] = [[0] * len(sizes) for sizes in targets]
    payload, at = [], start
    for _, i, k in order:
        sample, size = tracks[i].samples[k], targets[i][k]
        if len(sample) != size:
            sample += filler(size - len(sample), tracks[i].nal_length)
        offsets[i][k] = at
        payload.append(sample)
        at += size
    if at > 0xFFFFFFFF:
        raise SampleLayoutError("over 4 GB: the 32-bit chunk offsets of this layout cannot reach")
    for track, track_offsets in zip(tracks, offsets):
        stbl = track.stbl()
        stbl.children[-1] = _table(b"stco", track_offsets, "I")
    mdat = b"".join(payload)
    return ftyp.to_bytes() + moov.to_bytes() + struct.pack(">I4s", 8 + len(mdat), b"mdat"), mdat
