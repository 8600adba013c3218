#!/usr/bin/env python3
"""Drives SCALER's gripper fingers, law actuators behind law bridges, with the official ROBOTIS SDK.

Usage: sdk_bridge.py FRONT_PTY REAR_PTY > readings.json

SCALER (climbing) on chimney's emulated buses, held on its stand: a broadcast ping on
each bus (every device's model number), every joint held where it is, then the LF
finger (ID 12 on the front bus, a prismatic joint whose bridge counts 20 um a tick):
- Operating Mode 1 (velocity) asked with its torque off: the bridge runs position mode
  alone, so it answers with an error;
- Goal Position 2048 (closed), Present Position polled until ten reads in a row hold
  still, within 5 s of wall time;
- Goal Position 2048 + 1000 ticks (20 mm open), the same.
Prints what it read as JSON; tests/scaler.rs checks it against the finger's law.
"""
import json
import sys
import time

from dynamixel_sdk import COMM_SUCCESS, GroupSyncRead, GroupSyncWrite, PacketHandler, PortHandler

BAUD = 4_000_000
MODE, TORQUE, GOAL_POSITION, PRESENT_POSITION = 11, 64, 116, 132
FINGER = 12


def signed(v, bits):
    return v - (1 << bits) if v >= 1 << (bits - 1) else v


def check(res, err, what):
    assert res == COMM_SUCCESS and err == 0, f"{what}: result {res}, error {err}"


def main():
    ph = PacketHandler(2.0)
    ports = []
    for p in sys.argv[1:3]:
        port = PortHandler(p)
        assert port.openPort(), f"cannot open {p}"
        assert port.setBaudRate(BAUD)
        ports.append(port)
    out = {"models": {}}
    bus_ids = []
    for port in ports:
        found, res = ph.broadcastPing(port)
        assert res == COMM_SUCCESS, f"broadcast ping: result {res}"
        for i, (model, _fw) in found.items():
            out["models"][i] = model
        bus_ids.append(sorted(found))
    # Hold every joint where it is.
    for port, ids in zip(ports, bus_ids):
        g = GroupSyncRead(port, ph, PRESENT_POSITION, 4)
        for i in ids:
            g.addParam(i)
        assert g.txRxPacket() == COMM_SUCCESS
        here = {i: signed(g.getData(i, PRESENT_POSITION, 4), 32) for i in ids}
        if FINGER in here:
            out["start"] = here[FINGER]
        for addr, size, value in ((GOAL_POSITION, 4, lambda i: here[i]), (TORQUE, 1, lambda i: 1)):
            w = GroupSyncWrite(port, ph, addr, size)
            for i in ids:
                w.addParam(i, list(int(value(i)).to_bytes(size, "little", signed=True)))
            assert w.txPacket() == COMM_SUCCESS
    front = ports[0]

    check(*ph.write1ByteTxRx(front, FINGER, TORQUE, 0), "torque off")
    res, err = ph.write1ByteTxRx(front, FINGER, MODE, 1)
    out["velocity_mode"] = {"result": res, "error": err}
    m, res, err = ph.read1ByteTxRx(front, FINGER, MODE)
    check(res, err, "read mode")
    out["mode"] = m
    check(*ph.write1ByteTxRx(front, FINGER, TORQUE, 1), "torque on")

    def settle(goal, key):
        check(*ph.write4ByteTxRx(front, FINGER, GOAL_POSITION, goal), f"goal {goal}")
        reads, start = [], time.time()
        while time.time() - start < 5.0:
            v, res, err = ph.read4ByteTxRx(front, FINGER, PRESENT_POSITION)
            check(res, err, "present position")
            reads.append(signed(v, 32))
            if len(reads) >= 10 and max(reads[-10:]) - min(reads[-10:]) <= 1:
                break
            time.sleep(0.02)
        out[key] = reads

    settle(2048, "closed")
    settle(2048 + 1000, "open")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
