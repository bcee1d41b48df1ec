#!/usr/bin/env python3
"""Writes the seed corpora of tests/fuzz/corpus/<target>/seed-* (checked in).

Seeds are small valid inputs, one per shape the parser accepts, so the fuzzer
starts past the first checks; the files named crash-* / regress-* beside them
are inputs that once failed and are replayed by the suite (never rewritten
here). Run from anywhere: python3 tests/fuzz/make_seeds.py
"""
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def put(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, "seed-" + name), "wb") as f:
        f.write(data)


# --- can_frames: records of can_id u32 LE, len, 8 data bytes, time step ms.
def can(can_id, payload, step_ms=10, length=None):
    length = len(payload) if length is None else length
    return struct.pack("<IB", can_id, length) + payload.ljust(8, b"\0") + bytes([step_ms])

accel = can(0x034, struct.pack(">hhh", 0, 0, int(9.81 * 256)))
quat = can(0x021, struct.pack(">hhhh", 32767, 0, 0, 0))
stime = can(0x005, struct.pack(">I", 123456))
status_ok = can(0x011, struct.pack(">I", 1 << 1))
status_bad = can(0x011, struct.pack(">I", 0))
error_frame = can(0x20000000 | 0x200 | 0x40, bytes([0, 0, 0, 0, 0, 0, 12, 34]))
put("can_frames", "imu-stream", (status_ok + stime + quat + accel) * 4)
put("can_frames", "accel-only", accel * 6 + can(0x034, b"\1\2\3", 200))
put("can_frames", "filter-invalid", status_bad + quat + accel + can(0x021 | 0x40000000, b""))
put("can_frames", "bus-errors", error_frame + can(0x80001234, b"\0" * 8) + accel)

# --- odometry_datagram: flag byte (bit 0: harness fixes the CRC) + datagram.
def odom(seq, flags, t_ns, pos, q, header_size=88, extra=b""):
    body = struct.pack("<IHHIIQ3d4d", 0x444F5654, 1, header_size, seq, flags, t_ns, *pos, *q)
    body += struct.pack("<II", 0, 0) + extra
    crc = zlib.crc32(body) & 0xFFFFFFFF
    return body[:80] + struct.pack("<I", crc) + body[84:]

put("odometry_datagram", "valid", b"\0" + odom(7, 0, 1_000_000_000, (1.0, 2.0, 0.0), (1, 0, 0, 0)))
put("odometry_datagram", "realtime", b"\0" + odom(8, 1, 1_700_000_000_000_000_000, (0.5, -3.0, 0.1),
                                                  (0.7071068, 0, 0, 0.7071068)))
put("odometry_datagram", "longer-header", b"\1" + odom(9, 0, 5, (0, 0, 0), (1, 0, 0, 0), 96, b"\0" * 8))
put("odometry_datagram", "bad-crc", b"\0" + odom(1, 0, 1, (0, 0, 0), (1, 0, 0, 0))[:80] + b"\0" * 8)

# --- map_reassembler: records "u16 LE length, flag byte, datagram".
def read_magic():
    with open(os.path.join(HERE, "..", "..", "include", "travd", "travd_udp.h")) as f:
        for line in f:
            if line.startswith("#define TRAVD_UDP_MAGIC"):
                return int(line.split()[2].rstrip("uU"), 16)
    raise SystemExit("TRAVD_UDP_MAGIC not found")

MAGIC = read_magic()

def datagram(seq, chunk, chunks, w, h, first, cells, stream=1, ts=1000, pose_state=None):
    # 64 bytes: the first version-1 header (still accepted); with pose_state:
    # the 72 bytes travd sends (+ pose_state, reserved).
    size = 64 if pose_state is None else 72
    header = struct.pack("<IHHQQHHHHHHiiIIIII", MAGIC, 1, size, seq, ts, chunk, chunks, w, h, 40, 1, -400, -200,
                         first, len(cells), 0, 0, stream)
    if pose_state is not None:
        header += struct.pack("<II", pose_state, 0)
    body = header + b"".join(struct.pack("<BBh", *c) for c in cells)
    crc = zlib.crc32(body) & 0xFFFFFFFF
    body = body[:56] + struct.pack("<I", crc) + body[60:]
    return struct.pack("<HB", len(body), 0) + body

cells = [(i % 4, (i * 37) % 256, (i * 10 - 50) if i % 4 else -32768) for i in range(12)]
put("map_reassembler", "one-chunk", datagram(1, 0, 1, 4, 3, 0, cells))
put("map_reassembler", "two-chunks", datagram(2, 1, 2, 4, 3, 6, cells[6:]) + datagram(2, 0, 2, 4, 3, 0, cells[:6]))
put("map_reassembler", "stale-dup-restart",
    datagram(5, 0, 1, 4, 3, 0, cells) + datagram(4, 0, 1, 4, 3, 0, cells) + datagram(5, 0, 1, 4, 3, 0, cells)
    + datagram(1, 0, 1, 4, 3, 0, cells, stream=2))
put("map_reassembler", "header-72", datagram(3, 0, 1, 4, 3, 0, cells, pose_state=0x10001))
put("map_reassembler", "incomplete", datagram(7, 0, 3, 4, 3, 0, cells[:4]) + datagram(8, 2, 3, 4, 3, 8, cells[8:]))

# --- status_request: one request line.
for name, line in [("status", '{"cmd":"status"}'), ("config", '{"cmd":"config"}\r'),
                   ("watch", '{"cmd":"watch","period_ms":250}'), ("watch-default", '{"cmd":"watch"}'),
                   ("snapshot", '{"cmd": "snapshot"}'), ("unknown", '{"cmd":"' + "\u00e9x" * 40 + '"}'),
                   ("not-object", '["cmd","status"]'), ("blank", " \t")]:
    put("status_request", name, line)

# --- config: TOML text (the shipped files are seeds too, by copy).
for name in ("demo.toml", "robot.toml"):
    with open(os.path.join(HERE, "..", "..", "config", name), "rb") as f:
        put("config", name, f.read())
put("config", "small", "[label]\nrobot_height_m = 0.5\n[udp]\nenabled = true\nhost = \"127.0.0.1\"\n"
    "[can]\nimu_axes_in_camera = \"z,-x,-y\"\n")

# --- tum_sequence: depth.txt, groundtruth.txt, accelerometer.txt, calibration.txt, split by "\n@@\n".
depth = "# timestamp filename\n1.0 d.png\n1.033 d.png\n1.066 d.png\n"
gt = "# ground truth\n0.99 0 0 0 0 0 0 1\n1.04 0.1 0 0 0 0 0.0499792 0.9987503\n"
acc = "1.0 0 -9.81 0\n1.05 0.1 -9.8 0.05\n"
cal = "# fx fy cx cy depth_scale\n525 525 1.5 1.0 5000\n"
put("tum_sequence", "full", "\n@@\n".join([depth, gt, acc, cal]))
put("tum_sequence", "depth-only", depth)
put("tum_sequence", "no-calibration", "\n@@\n".join([depth, gt, acc]))
put("tum_sequence", "calibration-4", "\n@@\n".join(["1 d.png\n", "", "", "520.5\t519\t2\t1\n"]))

# --- fakenect_index: INDEX.txt naming the records the harness writes.
put("fakenect_index", "valid", "a-1.500000-150\nd-1.000000-100\nr-1.600000-160\nd-1.000000-100\n")
put("fakenect_index", "short-depth", "d-1.000000-100\nd-2.000000-200\n")
put("fakenect_index", "stops-at-empty", "d-1.000000-100\n\nd-3.000000-300\n")
put("fakenect_index", "unparsable", "depth.pgm\n")

# --- png: 16-bit grey PNGs (and one 8-bit the reader must refuse).
def png(width, height, bit_depth, colour, rows, interlace=0):
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, colour, 0, 0, interlace)
    raw = b"".join(b"\0" + r for r in rows)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")

put("png", "gray16-4x3", png(4, 3, 16, 0, [struct.pack(">4H", *(r * 1000 + c for c in range(4))) for r in range(3)]))
put("png", "gray16-1x1", png(1, 1, 16, 0, [b"\x13\x88"]))
put("png", "gray8-2x2", png(2, 2, 8, 0, [b"\1\2", b"\3\4"]))
put("png", "rgb16-1x1", png(1, 1, 16, 2, [b"\0\1\0\2\0\3"]))
