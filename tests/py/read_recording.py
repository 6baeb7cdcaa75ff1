"""Reads a Pursuit recording with the `mcap` package (and its ROS 1 decoder) and
prints one JSON object: every channel with its schema and message count, the
joint-command sequence numbers, one decoded message per service channel, the
metadata records. Used by tests/record_run.rs; nothing here is Pursuit's code."""

import json
import sys

from mcap.reader import make_reader
from mcap_ros1.decoder import DecoderFactory


def main(path):
    out = {"channels": {}, "metadata": {}, "decoded": {}}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        counts = summary.statistics.channel_message_counts
        for cid, ch in summary.channels.items():
            sc = summary.schemas.get(ch.schema_id)
            out["channels"][ch.topic] = {
                "message_encoding": ch.message_encoding,
                "schema_name": sc.name if sc else None,
                "schema_encoding": sc.encoding if sc else None,
                "schema_bytes": len(sc.data) if sc else 0,
                "metadata": dict(ch.metadata),
                "messages": counts.get(cid, 0),
            }
        seqs = []
        for _schema, ch, msg, decoded in reader.iter_decoded_messages(
            topics=[
                "/joint_state",
                "/joint_command",
                "/observation",
                "/ground_truth",
                "/status",
                "/plant_description",
            ],
            log_time_order=False,
        ):
            if ch.topic == "/joint_command":
                # Decoded by mcap-ros1-support from the channel's ros1msg schema.
                seqs.append(decoded.header.sequence)
            if ch.topic not in out["decoded"]:
                out["decoded"][ch.topic] = {
                    "sequence": decoded.header.sequence,
                    "stamp_ns": decoded.header.stamp_ns,
                    "publish_time": msg.publish_time,
                    "protocol_version": decoded.header.protocol_version,
                }
        errors = {"messages": 0, "with_position_error": 0, "last": None}
        for _schema, ch, msg in reader.iter_messages(topics=["/errors"]):
            e = json.loads(msg.data)
            errors["messages"] += 1
            if isinstance(e.get("position_error_mm"), (int, float)):
                errors["with_position_error"] += 1
            errors["last"] = e
        out["errors"] = errors
        for m in reader.iter_metadata():
            out["metadata"][m.name] = dict(m.metadata)
    gaps = sum(1 for a, b in zip(seqs, seqs[1:]) if b != a + 1)
    out["joint_command"] = {
        "count": len(seqs),
        "first": seqs[0] if seqs else None,
        "last": seqs[-1] if seqs else None,
        "gaps": gaps,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
