"""The K3GN server on a pty keeps serving when nobody drains its output (writes never block)."""

from __future__ import annotations

import os
import threading

from sensors.k3gn import K3GNMeter, K3GNServices, load_config, make_server
from sensors.k3gn.server import PtyPort, SerialServer

READ_PV = b"\x02010000101C00002000001\x03\x42"  # CompoWay/F read of the present value, unit 01
REPLY_BYTES = 25
#: more requests than any pty buffers replies for (Linux: a few kB to 64 kB)
REQUESTS = 20_000


def _serve_undrained(port: PtyPort, client: int, server: SerialServer, outcome: dict) -> None:
    """Send requests and step the server, never reading the replies; stop a while after the first drop."""
    for sent in range(1, REQUESTS + 1):
        os.write(client, READ_PV)
        served = server.protocol.served
        while server.protocol.served == served:  # each request is read and answered by a step
            server.step()
        if port.dropped_bytes and "first_drop" not in outcome:
            outcome["first_drop"] = sent
        if sent >= outcome.get("first_drop", REQUESTS) + 100:
            break
    outcome["sent"] = sent


def test_replies_nobody_reads_are_dropped_and_serving_goes_on():
    config = load_config()
    protocol = make_server(K3GNServices(K3GNMeter(config)), "compoway", 1)
    port = PtyPort()
    client = os.open(port.device_path, os.O_RDWR | os.O_NOCTTY)
    try:
        server = SerialServer(
            port,
            protocol,
            baud=9600,
            bits_per_character=config.comms.framing("compoway").bits_per_character,
            send_wait_s=0.0,
        )
        outcome: dict = {}
        worker = threading.Thread(target=_serve_undrained, args=(port, client, server, outcome), daemon=True)
        worker.start()
        worker.join(timeout=120)
        assert not worker.is_alive(), "the server blocked on a pty nobody reads"
        assert "first_drop" in outcome and outcome["sent"] == outcome["first_drop"] + 100
        assert protocol.served == outcome["sent"]  # every request answered, the later ones dropped
        buffered = REPLY_BYTES * outcome["sent"] - port.dropped_bytes
        assert 0 < buffered < REPLY_BYTES * outcome["sent"]
        os.set_blocking(client, False)
        drained = b""
        while True:  # the client reads at last: what the pty kept, then a fresh reply in full
            try:
                drained += os.read(client, 65536)
            except BlockingIOError:
                break
        assert len(drained) == buffered
        os.set_blocking(client, True)
        os.write(client, READ_PV)
        served = protocol.served
        while protocol.served == served:
            server.step()
        reply = os.read(client, REPLY_BYTES)
        assert len(reply) == REPLY_BYTES and reply[:1] == b"\x02" and reply[-2:-1] == b"\x03"
        assert drained[:REPLY_BYTES][:1] == b"\x02"
    finally:
        os.close(client)
        port.close()
