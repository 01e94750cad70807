#!/usr/bin/env python3
"""Check a recording's 3D scene with stock tools only: the `mcap` reader
(Foxglove's Python package) and `jsonschema`.

usage: validate_scene.py RECORDING.mcap SCHEMA_DIR

Every channel named by Foxglove schema must exist, carry the vendored
schema byte for byte, and every message on it must validate against that
schema made strict (every listed property required, none other allowed:
Foxglove's published schemas require nothing, so a plain check would pass
an empty object). Prints one JSON line of message counts per schema.
Exit 0 valid, 1 invalid, 3 a tool is missing.
"""
import json
import os
import sys

try:
    import jsonschema
    from mcap.reader import make_reader
except ImportError as e:  # the Rust test decides whether a missing tool fails
    print(f"missing Python package: {e.name} (pip install -r tests/requirements.txt)", file=sys.stderr)
    sys.exit(3)

NAMES = ["foxglove.FrameTransforms", "foxglove.SceneUpdate", "foxglove.Log"]


def strict(s):
    """The same schema with every property required and no others allowed."""
    if isinstance(s, dict):
        s = {k: strict(v) for k, v in s.items()}
        if s.get("type") == "object" and "properties" in s:
            s["required"] = sorted(s["properties"].keys())
            s["additionalProperties"] = False
        return s
    if isinstance(s, list):
        return [strict(x) for x in s]
    return s


def main():
    path, schema_dir = sys.argv[1], sys.argv[2]
    vendored = {}
    for n in NAMES:
        with open(os.path.join(schema_dir, n.split(".")[1] + ".json"), "rb") as f:
            vendored[n] = f.read()
    validators = {n: jsonschema.Draft202012Validator(strict(json.loads(b))) for n, b in vendored.items()}
    counts = {n: 0 for n in NAMES}
    seen = set()
    errors = []
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            if schema is None or schema.name not in validators:
                continue
            if schema.name not in seen:
                seen.add(schema.name)
                if schema.encoding != "jsonschema" or channel.message_encoding != "json":
                    errors.append(f"{channel.topic}: encodings {schema.encoding}/{channel.message_encoding}")
                if schema.data != vendored[schema.name]:
                    errors.append(f"{channel.topic}: schema differs from the vendored {schema.name}")
            counts[schema.name] += 1
            for e in validators[schema.name].iter_errors(json.loads(message.data)):
                if len(errors) < 20:
                    errors.append(f"{channel.topic} message {message.sequence}: {e.message} at {list(e.absolute_path)}")
    for n in NAMES:
        if counts[n] == 0:
            errors.append(f"no message with schema {n}")
    print(json.dumps(counts))
    for e in errors:
        print(e, file=sys.stderr)
    sys.exit(1 if errors else 0)


if __name__ == "__main__":
    main()
