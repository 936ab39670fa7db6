#!/usr/bin/env python3
"""patch_cache.py IN OUT FIELD VALUE: copy the dynamics cache file IN (src/dynamics/dyn_run.c)
to OUT with one field of its dyn_load_summary set to VALUE (every element of an array field)
and the FNV-1a checksum recomputed, so that only the field check can refuse it."""
import struct
import sys

NBOX, NWS, BINS, SERIES = 8, 4, 36, 2048
# (name, struct format, count) in the order of dyn_load_summary (dynamics.h)
FIELDS = [("speed_m_s", "d", 1), ("duration_s", "d", 1), ("n_samples", "q", 1),
          ("rows", "i", 1), ("rollers_per_row", "i", 1)]
FIELDS += [(n, "d", NBOX * 2) for n in ("row_mean_n", "row_rms_n", "row_peak_n",
                                        "axial_mean_n", "axial_rms_n", "axial_peak_n")]
FIELDS += [("roller_peak_n", "d", NBOX), ("damping_power_w", "d", NBOX * 2),
           ("bin_mean_n", "d", NBOX * 2 * BINS), ("bin_count", "q", NBOX * 2 * BINS),
           ("motor_power_w", "d", NWS), ("traction_n", "d", NWS), ("mesh_rms_n", "d", NWS),
           ("series_n", "i", 1), ("pad", "i", 1), ("series_dt_s", "d", 1),
           ("series_radial_n", "d", NBOX * 2 * SERIES), ("series_axial_n", "d", NBOX * 2 * SERIES)]


def fnv1a(data):
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def main():
    src, dst, field, value = sys.argv[1:5]
    raw = open(src, "rb").read()
    size, key_len = struct.unpack_from("<I", raw, 12)[0], struct.unpack_from("<Q", raw, 24)[0]
    start = 32 + key_len
    summary = bytearray(raw[start:start + size])
    off = 0
    for name, fmt, n in FIELDS:
        if name == field:
            v = int(float(value)) if fmt in "qi" else float(value)
            for i in range(n):
                struct.pack_into("<" + fmt, summary, off + i * struct.calcsize(fmt), v)
        off += n * struct.calcsize(fmt)
    assert off == size, (off, size)
    out = raw[:start] + bytes(summary) + struct.pack("<Q", fnv1a(bytes(summary)))
    open(dst, "wb").write(out)


main()
