#!/usr/bin/env python3
"""Compares two loader outputs (rows of 16-hex-digit doubles) value by value, or a loader output
with a CSV of the runner / main job (--csv FILE: the CSV's rows are matched by time, columns by
name). Prints how many values differ, where the first ones are, and the largest difference in ulps."""
import struct
import sys

COLUMNS = ["time", "pitch", "yaw", "pitch_rate", "yaw_rate", "u1", "u2", "pitch_ref", "yaw_ref",
           "u1_unquantized", "u2_unquantized", "z1", "z2", "z3", "z4", "z_norm", "mu", "z_track", "u_total"]


def bits_to_float(h):
    return struct.unpack("<d", struct.pack("<Q", int(h, 16)))[0]


def ordered(x):
    """The double as an integer whose differences count ulps."""
    i = struct.unpack("<q", struct.pack("<d", x))[0]
    return i if i >= 0 else -(i & 0x7FFFFFFFFFFFFFFF)


def read_hex(path):
    return [[bits_to_float(h) for h in line.split()] for line in open(path)]


def read_csv(path):
    lines = open(path).read().splitlines()
    names = lines[0].split(",")
    rows = {}
    for line in lines[1:]:
        values = [float(v) for v in line.split(",")]
        rows[values[names.index("time")]] = dict(zip(names, values))
    return rows


def main():
    args = sys.argv[1:]
    if args[0] == "--csv":
        csv, hexfile = read_csv(args[1]), read_hex(args[2])
        pairs = []
        for row in hexfile:
            if row[0] in csv:
                ref = csv[row[0]]
                pairs += [(row[0], c, ref[c], row[j]) for j, c in enumerate(COLUMNS) if c in ref]
        compared_rows = len({p[0] for p in pairs})
    else:
        a, b = read_hex(args[0]), read_hex(args[1])
        if len(a) != len(b):
            print(f"row counts differ: {len(a)} vs {len(b)}")
        pairs = [(ra[0], COLUMNS[j], x, y) for ra, rb in zip(a, b) for j, (x, y) in enumerate(zip(ra, rb))]
        compared_rows = min(len(a), len(b))
    differ = [(t, c, x, y) for t, c, x, y in pairs if struct.pack("<d", x) != struct.pack("<d", y)]
    print(f"{compared_rows} rows, {len(pairs)} values compared, {len(differ)} differ in their bits")
    if differ:
        worst = max(differ, key=lambda d: abs(ordered(d[2]) - ordered(d[3])))
        print(f"first at t = {differ[0][0]!r} ({differ[0][1]}); largest {abs(ordered(worst[2]) - ordered(worst[3]))} ulp "
              f"at t = {worst[0]!r} ({worst[1]}: {worst[2]!r} vs {worst[3]!r})")
        by_col = {}
        for d in differ:
            by_col[d[1]] = by_col.get(d[1], 0) + 1
        print("per column:", by_col)
        sys.exit(1)


if __name__ == "__main__":
    main()
