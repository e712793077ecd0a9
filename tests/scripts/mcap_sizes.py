#!/usr/bin/env python3
"""Bytes of a run.mcap per topic and per simulated hour, read with the `mcap` package from PyPI.

Usage: mcap_sizes.py RUN.mcap [RUN.mcap ...]
Prints one table per file: per topic the message count, the uncompressed message bytes and
their MB per simulated hour; then the file's size on disk and its MB per simulated hour.
Simulated time is the last log time in the file (log time = simulation time)."""
import os
import sys

from mcap.reader import make_reader


def sizes(path: str) -> dict:
    topics = {}
    last_ns = 0
    level = None
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            t = topics.setdefault(channel.topic, [0, 0])
            t[0] += 1
            t[1] += len(message.data)
            last_ns = max(last_ns, message.log_time)
        try:
            for m in reader.iter_metadata():
                if m.name == "multicruise.recording":
                    level = m.metadata.get("record_level")
        except Exception:  # files written before the metadata record existed
            pass
    return {
        "topics": topics,
        "sim_s": last_ns / 1e9,
        "file_bytes": os.path.getsize(path),
        "level": level,
    }


def main(paths: list) -> None:
    for path in paths:
        s = sizes(path)
        per_h = 3600.0 / s["sim_s"] if s["sim_s"] > 0 else 0.0
        print(f"{path}: {s['sim_s']:.1f} s simulated, record level {s['level'] or '-'}")
        print(f"  {'topic':<12} {'messages':>9} {'JSON MB':>9} {'JSON MB/h':>10}")
        total = 0
        for topic, (count, nbytes) in sorted(s["topics"].items()):
            total += nbytes
            print(f"  {topic:<12} {count:>9} {nbytes / 1e6:>9.2f} {nbytes / 1e6 * per_h:>10.2f}")
        print(f"  {'all':<12} {'':>9} {total / 1e6:>9.2f} {total / 1e6 * per_h:>10.2f}")
        fb = s["file_bytes"]
        print(f"  file on disk: {fb / 1e6:.2f} MB = {fb / 1e6 * per_h:.2f} MB per simulated hour")


if __name__ == "__main__":
    main(sys.argv[1:])
