#!/usr/bin/env python3
"""Validates every message of a run.mcap against the JSON schema embedded in its channel, with the
`jsonschema` package (not the Rust code that wrote it), and every /scene message also against
Foxglove's official foxglove.SceneUpdate schema vendored in tests/fixtures/foxglove/.

Usage: validate_mcap.py RUN.mcap OFFICIAL_SCENE_SCHEMA.json
Prints JSON: per topic the message count and the number of invalid messages with the first
errors (path and message); whether /scene's embedded schema equals the official one; and the
file's recording metadata."""
import json
import sys

import jsonschema
from mcap.reader import make_reader


def validator(schema: dict):
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def main(path: str, official_path: str) -> None:
    with open(official_path, "rb") as f:
        official = json.load(f)
    official_v = validator(official)
    validators = {}
    topics = {}
    scene_schema_is_official = None
    with open(path, "rb") as f:
        reader = make_reader(f)
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        for schema, channel, message in reader.iter_messages():
            topic = channel.topic
            if topic not in validators:
                embedded = json.loads(schema.data)
                validators[topic] = validator(embedded)
                if topic == "/scene":
                    scene_schema_is_official = embedded == official
            t = topics.setdefault(topic, {"count": 0, "invalid": 0, "errors": []})
            t["count"] += 1
            doc = json.loads(message.data)
            checks = [("embedded", validators[topic])]
            if topic == "/scene":
                checks.append(("official", official_v))
            bad = False
            for name, v in checks:
                for e in v.iter_errors(doc):
                    bad = True
                    if len(t["errors"]) < 5:
                        where = "/".join(str(p) for p in e.absolute_path)
                        t["errors"].append(f"{name} schema, t = {message.log_time / 1e9} s, at /{where}: {e.message}")
            t["invalid"] += bad
    json.dump(
        {
            "topics": topics,
            "scene_schema_is_official": scene_schema_is_official,
            "metadata": metadata,
        },
        sys.stdout,
        sort_keys=True,
    )


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
