"""A Foxglove WebSocket client (protocol foxglove.sdk.v1, the Foxglove SDK's server),
written against the protocol's spec with the `websockets` package: connects, reads
the server info and the channel advertisements, subscribes to one topic, counts
its message-data frames for a while and prints one JSON object. Used by
tests/view_foxglove.rs."""

import argparse
import json
import os
import struct
import time

from websockets.sync.client import connect

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", required=True)
    ap.add_argument("--topic", default="/scene")
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--advertise-timeout", type=float, default=10.0)
    args = ap.parse_args()
    # Off the last CPU, which the daemon's control thread takes (docs/interface.md).
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) > 1:
        os.sched_setaffinity(0, cpus[:-1])
    out = {"server_info": None, "channel": None, "messages": 0}
    with connect(args.url, subprotocols=[SUBPROTOCOL], open_timeout=10) as ws:
        out["subprotocol"] = ws.subprotocol
        deadline = time.monotonic() + args.advertise_timeout
        channel = None
        while channel is None and time.monotonic() < deadline:
            msg = ws.recv(timeout=max(0.01, deadline - time.monotonic()))
            if isinstance(msg, bytes):
                continue
            v = json.loads(msg)
            if v.get("op") == "serverInfo":
                out["server_info"] = {"name": v.get("name"), "capabilities": v.get("capabilities")}
            elif v.get("op") == "advertise":
                for c in v.get("channels", []):
                    out.setdefault("topics", []).append(c["topic"])
                    if c["topic"] == args.topic:
                        channel = c
        if channel is None:
            out["error"] = f"{args.topic} not advertised within {args.advertise_timeout} s"
            print(json.dumps(out))
            return
        out["channel"] = {
            "id": channel["id"],
            "schema_name": channel.get("schemaName"),
            "encoding": channel.get("encoding"),
            "schema_encoding": channel.get("schemaEncoding"),
            "metadata": channel.get("metadata", {}),
        }
        sub_id = 7
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": sub_id, "channelId": channel["id"]}]}))
        first = last = None
        n = 0
        sizes = []
        log_times = []
        end = time.monotonic() + args.seconds + args.advertise_timeout
        while time.monotonic() < end:
            if first is not None and time.monotonic() - first >= args.seconds:
                break
            try:
                msg = ws.recv(timeout=0.5)
            except TimeoutError:
                continue
            if not isinstance(msg, bytes) or len(msg) < 13 or msg[0] != MESSAGE_DATA:
                continue
            sid, log_time = struct.unpack_from("<IQ", msg, 1)
            if sid != sub_id:
                continue
            now = time.monotonic()
            if first is None:
                first = now
            last = now
            n += 1
            sizes.append(len(msg) - 13)
            log_times.append(log_time)
        out["messages"] = n
        out["span_s"] = (last - first) if n > 1 else 0.0
        out["rate_hz"] = (n - 1) / out["span_s"] if n > 1 and out["span_s"] > 0 else 0.0
        out["min_payload_bytes"] = min(sizes) if sizes else 0
        out["log_times_increasing"] = all(b > a for a, b in zip(log_times, log_times[1:]))
    print(json.dumps(out))


if __name__ == "__main__":
    main()
