#!/usr/bin/env python3
"""Decodes every message of a wair log with readers independent of wair: the Python `mcap`
package (CRCs checked) with `mcap-protobuf-support` for the protobuf channels (the scene, from
the file's own descriptor sets) and `json` for the wair topics, each JSON message checked against
the jsonschema stored in the file. Also checks message counts against the summary statistics,
the data- and summary-section CRCs, and the `wair.run` record.

Usage: scripts/decode-check LOG.mcap [LOG.mcap ...]   (the wrapper sets up a venv)
Exit code 0 if every message of every log decodes and every check holds, else 1.
"""

import json
import struct
import sys
import zlib
from collections import Counter

from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


class JsonDecoderFactory(McapDecoderFactory):
    """`json` messages with a `jsonschema` schema, decoded with the standard library."""

    def decoder_for(self, message_encoding, schema):
        if message_encoding == "json" and schema is not None and schema.encoding == "jsonschema":
            return lambda data: json.loads(data)
        return None


EXPECTED = {
    "/tf": ("foxglove.FrameTransforms", "protobuf"),
    "/scene": ("foxglove.SceneUpdate", "protobuf"),
    "/terrain": ("foxglove.SceneUpdate", "protobuf"),
    "/grf": ("wair.Grf", "json"),
    "/cone_use": ("wair.ConeUse", "json"),
    "/thrust": ("wair.Thrust", "json"),
    "/joints": ("wair.Joints", "json"),
    "/body": ("wair.Body", "json"),
    "/mpc": ("wair.Mpc", "json"),
    "/plan": ("wair.Plan", "json"),
}
FOOTER_LEN = 1 + 8 + 8 + 8 + 4  # opcode, length, summary_start, summary_offset_start, summary_crc
MAGIC_LEN = 8


def conforms(schema, value, where):
    """Errors of `value` against the subset of jsonschema that schemars emits."""
    t = schema.get("type")
    errors = []
    if t == "object":
        if not isinstance(value, dict):
            return [f"{where}: expected an object"]
        props = schema.get("properties", {})
        for key in schema.get("required", []):
            if key not in value:
                errors.append(f"{where}: missing required field {key}")
        for key, v in value.items():
            if key not in props:
                errors.append(f"{where}: field {key} not in the schema")
            else:
                errors += conforms(props[key], v, f"{where}.{key}")
    elif t == "array":
        if not isinstance(value, list):
            return [f"{where}: expected an array"]
        n = len(value)
        if n < schema.get("minItems", 0) or n > schema.get("maxItems", n):
            errors.append(f"{where}: {n} items outside [{schema.get('minItems')}, {schema.get('maxItems')}]")
        for i, v in enumerate(value):
            errors += conforms(schema.get("items", {}), v, f"{where}[{i}]")
    elif t in ("number", "integer"):
        if value is None:
            errors.append(f"{where}: null (a NaN?) where a number belongs")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            errors.append(f"{where}: expected a number")
        elif t == "integer" and not float(value).is_integer():
            errors.append(f"{where}: expected an integer")
    elif t == "string":
        if not isinstance(value, str):
            errors.append(f"{where}: expected a string")
    elif t == "boolean":
        if not isinstance(value, bool):
            errors.append(f"{where}: expected a boolean")
    else:
        errors.append(f"{where}: schema type {t!r} is not one Foxglove reads")
    return errors


def check_section_crcs(buf):
    """Data-section and summary-section CRCs (MCAP spec: DataEnd and Footer records)."""
    problems = []
    footer = buf[-(MAGIC_LEN + FOOTER_LEN) : -MAGIC_LEN]
    opcode, length, summary_start, _, summary_crc = struct.unpack("<BQQQI", footer)
    if opcode != 0x02 or length != 20:
        return ["no footer record before the end magic"]
    data_end = summary_start - 13 if summary_start else len(buf) - MAGIC_LEN - FOOTER_LEN - 13
    op, ln, data_crc = struct.unpack("<BQI", buf[data_end : data_end + 13])
    if op != 0x0F or ln != 4:
        problems.append("no DataEnd record before the summary")
    elif data_crc and zlib.crc32(buf[:data_end]) != data_crc:
        problems.append("data section CRC mismatch")
    if summary_start and summary_crc:
        if zlib.crc32(buf[summary_start : len(buf) - MAGIC_LEN - 4]) != summary_crc:
            problems.append("summary section CRC mismatch")
    if not data_crc:
        problems.append("data section CRC not written")
    if summary_start and not summary_crc:
        problems.append("summary section CRC not written")
    return problems


def check(path):
    problems = []
    with open(path, "rb") as f:
        buf = f.read()
    problems += check_section_crcs(buf)
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory(), JsonDecoderFactory()])
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            return [f"{path}: no summary statistics"]
        channels = {c.topic: c for c in summary.channels.values()}
        schemas = summary.schemas
        for topic, (schema_name, encoding) in EXPECTED.items():
            c = channels.get(topic)
            if c is None:
                problems.append(f"no channel {topic}")
            elif c.message_encoding != encoding or schemas[c.schema_id].name != schema_name:
                problems.append(f"{topic}: {schemas[c.schema_id].name}/{c.message_encoding}, expected {schema_name}/{encoding}")
        json_schemas = {
            c.topic: json.loads(schemas[c.schema_id].data) for c in summary.channels.values() if c.message_encoding == "json"
        }
        counts = Counter()
        last_time = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            counts[channel.topic] += 1
            if message.log_time < last_time.get(channel.topic, 0):
                problems.append(f"{channel.topic}: log time goes back at {message.log_time} ns")
            last_time[channel.topic] = message.log_time
            if channel.message_encoding == "json":
                errs = conforms(json_schemas[channel.topic], decoded, channel.topic)
                if errs:
                    problems += [f"{e} (message at {message.log_time} ns)" for e in errs[:3]]
            elif channel.message_encoding == "protobuf":
                if not decoded.IsInitialized():
                    problems.append(f"{channel.topic}: protobuf message at {message.log_time} ns not initialized")
            else:
                problems.append(f"{channel.topic}: unexpected encoding {channel.message_encoding}")
        stats = summary.statistics
        total = sum(counts.values())
        if total != stats.message_count:
            problems.append(f"decoded {total} messages, statistics say {stats.message_count}")
        for cid, n in stats.channel_message_counts.items():
            topic = summary.channels[cid].topic
            if counts[topic] != n:
                problems.append(f"{topic}: decoded {counts[topic]}, statistics say {n}")
        run = [m for m in reader.iter_metadata() if m.name == "wair.run"]
        if len(run) != 1:
            problems.append(f"{len(run)} wair.run records")
        elif run[0].metadata.get("format") != "wair-log/2":
            problems.append(f"wair.run format {run[0].metadata.get('format')!r}")
    print(f"{path}: {total} messages decoded on {len(counts)} channels, {stats.chunk_count} chunks (CRCs checked)")
    for topic in sorted(counts):
        c = channels[topic]
        print(f"  {topic:<10} {schemas[c.schema_id].name:<26} {c.message_encoding:<9} {counts[topic]:>7}")
    return [f"{path}: {p}" for p in problems]


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    problems = []
    for path in sys.argv[1:]:
        try:
            problems += check(path)
        except Exception as e:  # a reader exception is a failed check, reported with the file
            problems.append(f"{path}: {type(e).__name__}: {e}")
    for p in problems[:30]:
        print(f"decode-check: {p}", file=sys.stderr)
    if len(problems) > 30:
        print(f"decode-check: ... and {len(problems) - 30} more", file=sys.stderr)
    print("decode-check: " + ("FAILED" if problems else "every message decoded, every check held"))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
