"""Reads an MCAP file with the official `mcap` reader, CRCs validated, and prints what it
holds as JSON: the schema and encoding of every topic, message counts, the metadata
records, and the first message of each topic decoded.

Used by the end-to-end logging test (tests/logging_cli.rs); exits non-zero on any error.
"""

import json
import sys

from mcap.reader import make_reader


def main(path: str) -> None:
    topics: dict[str, dict] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            raise SystemExit(f"{path}: no summary section (the file was not finished)")
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        last_time = -1
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            entry = topics.setdefault(
                channel.topic,
                {
                    "schema": schema.name if schema else None,
                    "schema_encoding": schema.encoding if schema else None,
                    "message_encoding": channel.message_encoding,
                    "count": 0,
                    "first": json.loads(message.data),
                },
            )
            # Every message must be JSON that parses.
            json.loads(message.data)
            entry["count"] += 1
            last_time = max(last_time, message.log_time)
        chunks = len(summary.chunk_indexes)
        compression = sorted({c.compression for c in summary.chunk_indexes})
    print(
        json.dumps(
            {
                "topics": topics,
                "metadata": metadata,
                "chunks": chunks,
                "compression": compression,
                "last_log_time_ns": last_time,
            }
        )
    )


if __name__ == "__main__":
    main(sys.argv[1])
