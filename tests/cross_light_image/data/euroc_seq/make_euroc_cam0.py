#!/usr/bin/env python3
"""Writes mav0/cam0 of a made-up EuRoC sequence: EuRoC's data.csv (CRLF, its header), a cam0 sensor.yaml in EuRoC's
form and two 752 x 480 8-bit grey PNGs named by their timestamps (the first two of V1_01_easy's cam0), a horizontal
ramp (value = column % 256) and a vertical one (value = row % 256), so a test can check every pixel's place.
Plain zlib + struct: no imaging package needed. Run from this folder: /usr/bin/python3 make_euroc_cam0.py"""
import pathlib
import struct
import zlib

W, H = 752, 480
STAMPS = [1403715273262142976, 1403715273312143104]


def png(path, pixel):
    raw = b"".join(b"\x00" + bytes(pixel(u, v) for u in range(W)) for v in range(H))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", W, H, 8, 0, 0, 0, 0)  # 8-bit grey
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 9)) +
                     chunk(b"IEND", b""))


cam = pathlib.Path("mav0/cam0")
(cam / "data").mkdir(parents=True, exist_ok=True)
rows = ["#timestamp [ns],filename"] + ["%d,%d.png" % (t, t) for t in STAMPS]
(cam / "data.csv").write_bytes(("\r\n".join(rows) + "\r\n").encode())
png(cam / "data" / ("%d.png" % STAMPS[0]), lambda u, v: u % 256)
png(cam / "data" / ("%d.png" % STAMPS[1]), lambda u, v: v % 256)
(cam / "sensor.yaml").write_text("""%YAML:1.0
# made-up camera in EuRoC's cam0 form (slvnav test data)
sensor_type: camera
comment: VI-Sensor cam0 (MT9M034), made-up values
T_BS:
  cols: 4
  rows: 4
  data: [1.0, 0.0, 0.0, 0.0,
         0.0, 1.0, 0.0, 0.0,
         0.0, 0.0, 1.0, 0.0,
         0.0, 0.0, 0.0, 1.0]
rate_hz: 20
resolution: [752, 480]
camera_model: pinhole
intrinsics: [458.654, 457.296, 367.215, 248.375]
distortion_model: radial-tangential
distortion_coefficients: [0.0, 0.0, 0.0, 0.0]
""")
