#!/usr/bin/env python3
"""Drives chimney's emulated Dynamixel buses with the official ROBOTIS SDK over ptys.

Usage: sdk_client.py LEFT_PTY RIGHT_PTY > readings.json

Pings every ID (1-18 on the left bus, 19-36 on the right), reads present positions
(sync read), turns torque on holding those positions, sync-writes a new goal for the
LM leg (its rest pose, folded up), waits, then sync-reads positions and bulk-reads
positions and currents. Prints what it read as JSON; the Rust test compares it with the
simulation's joint state.
"""
import json
import math
import sys
import time

from dynamixel_sdk import COMM_SUCCESS, GroupBulkRead, GroupSyncRead, GroupSyncWrite
from sdk_common import open_buses, signed

BAUD = 1_000_000
ADDR_TORQUE, ADDR_GOAL, ADDR_CURRENT, ADDR_POSITION = 64, 116, 126, 132


def ticks(q):
    return 2048 + round(q * 4096 / (2 * math.pi))


def main():
    ph, ports = open_buses(sys.argv[1:3], BAUD)
    bus_ids = [list(range(1, 19)), list(range(19, 37))]
    out = {"ping": {}, "positions_before": {}, "positions": {}, "bulk_positions": {}, "bulk_currents": {}, "goals": {}}

    for port, ids in zip(ports, bus_ids):
        for i in ids:
            model, res, err = ph.ping(port, i)
            assert res == COMM_SUCCESS, f"ping {i}: {ph.getTxRxResult(res)}"
            out["ping"][i] = model

    def sync_read_positions(port, ids):
        g = GroupSyncRead(port, ph, ADDR_POSITION, 4)
        for i in ids:
            g.addParam(i)
        res = g.txRxPacket()
        assert res == COMM_SUCCESS, ph.getTxRxResult(res)
        return {i: signed(g.getData(i, ADDR_POSITION, 4), 32) for i in ids}

    for port, ids in zip(ports, bus_ids):
        out["positions_before"].update(sync_read_positions(port, ids))

    # Hold where they are, torque on; then fold LM (coxa 7-8, femur 9-10, tibia 11-12) to its rest pose.
    rest = {7: ticks(0.0), 8: ticks(0.0), 9: ticks(-1.2), 10: ticks(-1.2), 11: ticks(2.4), 12: ticks(2.4)}
    for port, ids in zip(ports, bus_ids):
        for value, addr, size in (("hold", ADDR_GOAL, 4), ("torque", ADDR_TORQUE, 1)):
            g = GroupSyncWrite(port, ph, addr, size)
            for i in ids:
                v = out["positions_before"][i] if value == "hold" else 1
                g.addParam(i, list(int(v).to_bytes(size, "little", signed=True)))
            assert g.txPacket() == COMM_SUCCESS
    g = GroupSyncWrite(ports[0], ph, ADDR_GOAL, 4)
    for i, v in rest.items():
        g.addParam(i, list(int(v).to_bytes(4, "little", signed=True)))
        out["goals"][i] = v
    assert g.txPacket() == COMM_SUCCESS
    time.sleep(1.5)

    for port, ids in zip(ports, bus_ids):
        out["positions"].update(sync_read_positions(port, ids))
        b = GroupBulkRead(port, ph)
        for i in ids:
            # Alternate: even IDs position, odd IDs current (bulk read mixes items).
            if i % 2 == 0:
                b.addParam(i, ADDR_POSITION, 4)
            else:
                b.addParam(i, ADDR_CURRENT, 2)
        res = b.txRxPacket()
        assert res == COMM_SUCCESS, ph.getTxRxResult(res)
        for i in ids:
            if i % 2 == 0:
                out["bulk_positions"][i] = signed(b.getData(i, ADDR_POSITION, 4), 32)
            else:
                out["bulk_currents"][i] = signed(b.getData(i, ADDR_CURRENT, 2), 16)
    for port in ports:
        port.closePort()
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
