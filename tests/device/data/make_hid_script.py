#!/usr/bin/env python3
"""Writes mu-imu-hid-stream.script: an umockdev script for /dev/hidraw0 of the reference
μ-IMU (docs/device-protocol.md): the start command, 30 input reports of 9 frames 10 ms apart,
one malformed report (unknown id), then the stop command. Run it again after changing it."""
import struct

def encode(data: bytes) -> bytes:
    # umockdev script data: bytes below 32 as ^(b+64), '^' as ^`, others verbatim.
    out = bytearray()
    for b in data:
        if b < 32:
            out += b'^' + bytes([b + 64])
        elif b == 0x5E:
            out += b'^`'
        else:
            out.append(b)
    return bytes(out)

def report(seq: int, frames, temp_centi: int) -> bytes:
    r = bytearray(64)
    r[0] = 0x01
    r[1] = 0x01
    struct.pack_into('<HBBh', r, 2, seq & 0xFFFF, len(frames), 0, temp_centi)
    for k, (x, y, z) in enumerate(frames):
        struct.pack_into('<hhh', r, 8 + 6 * k, x, y, z)
    return bytes(r)

lines = [b'w 0 ' + encode(bytes([2, 1, 0x64, 0, 0, 0, 0, 0]))]
for i in range(30):
    frames = [(3 + k, -5, 250) for k in range(9)]
    lines.append(b'r 10 ' + encode(report(9 * i, frames, 2250)))
    if i == 14:
        bad = bytearray(report(0, frames, 0))
        bad[0] = 0x09
        lines.append(b'r 10 ' + encode(bytes(bad)))
lines.append(b'w 0 ' + encode(bytes([2, 0, 0, 0, 0, 0, 0, 0])))
with open('mu-imu-hid-stream.script', 'wb') as f:
    f.write(b'\n'.join(lines) + b'\n')
