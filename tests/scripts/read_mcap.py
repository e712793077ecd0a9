#!/usr/bin/env python3
"""Independent MCAP reader for the tests: reads a run.mcap with the `mcap` package from PyPI
(not the Rust crate that wrote it) and prints, as JSON, per topic: the message count, the schema
name and encodings, and whether every message decoded as JSON; plus the file's own statistics
from its summary section (which exists only if the file was finished); and the texts of the
/events messages in order."""
import json
import sys

from mcap.reader import make_reader


def main(path: str) -> None:
    topics = {}
    events = []
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages():
            t = topics.setdefault(
                channel.topic,
                {
                    "count": 0,
                    "schema": schema.name if schema else None,
                    "schema_encoding": schema.encoding if schema else None,
                    "message_encoding": channel.message_encoding,
                    "all_json": True,
                    "last_log_time_ns": 0,
                },
            )
            t["count"] += 1
            t["last_log_time_ns"] = max(t["last_log_time_ns"], message.log_time)
            try:
                decoded = json.loads(message.data)
                if channel.topic == "/events":
                    events.append(decoded.get("text"))
            except ValueError:
                t["all_json"] = False
    out = {
        "topics": topics,
        "events": events,
        "finished": summary is not None and summary.statistics is not None,
        "statistics_message_count": summary.statistics.message_count if summary and summary.statistics else None,
    }
    json.dump(out, sys.stdout, sort_keys=True)


if __name__ == "__main__":
    main(sys.argv[1])
