#!/usr/bin/env python3
"""Drives SCALER's XM430-W350s in their other operating modes with the official ROBOTIS SDK.

Usage: sdk_modes.py FRONT_PTY REAR_PTY > readings.json

SCALER (walking) on chimney's emulated buses, held on its stand: pings the 24 servos,
holds every joint where it is, then
- LF_shoulder (IDs 1, 2) in velocity mode (Operating Mode 1): Goal Velocity 15
  (0.229 rpm units: 0.36 rad/s), reading Present Velocity after 1 s, then 0, reading it
  again after 1 s;
- RF_shoulder (IDs 7, 8) in current-based position mode (5): Goal Current 5
  (2.69 mA units: 13 mA, 0.024 N·m a servo) and a goal 0.6 rad away, reading Present
  Current, Present Velocity and Present Position as it moves.
Prints what it read as JSON; tests/suite/scaler.rs checks it against the firmware laws.
"""
import json
import math
import sys
import time

from sdk_common import (GOAL_CURRENT, GOAL_POSITION, GOAL_VELOCITY, MODE, PRESENT_CURRENT, PRESENT_POSITION,
                        PRESENT_VELOCITY, TORQUE, check, hold_where_they_are, open_buses, patient, signed)

# SCALER's two RS-485 chains.
SCALER_BAUD = 4_000_000


def main():
    ph, ports = open_buses(sys.argv[1:3], SCALER_BAUD)
    bus_ids = [list(range(1, 13)), list(range(13, 25))]
    out = {"ping": {}, "velocity": [], "velocity_after_stop": [], "current": [], "modes": {}}
    for port, ids in zip(ports, bus_ids):
        for i in ids:
            model, res, err = ph.ping(port, i)
            check(res, err, f"ping {i}")
            out["ping"][i] = model
    # Hold every joint where it is.
    for port, ids in zip(ports, bus_ids):
        hold_where_they_are(ph, port, ids)
    front = ports[0]

    def read2(i, addr):
        read = ph.read4ByteTxRx if addr != PRESENT_CURRENT else ph.read2ByteTxRx
        v, res, err = patient(lambda: read(front, i, addr))
        check(res, err, f"read {addr} of {i}")
        return signed(v, 32 if addr != PRESENT_CURRENT else 16)

    def set_mode(ids, mode):
        for i in ids:
            check(*patient(lambda: ph.write1ByteTxRx(front, i, TORQUE, 0)), f"torque off {i}")
            check(*patient(lambda: ph.write1ByteTxRx(front, i, MODE, mode)), f"mode {mode} on {i}")
            check(*patient(lambda: ph.write1ByteTxRx(front, i, TORQUE, 1)), f"torque on {i}")
            m, res, err = patient(lambda: ph.read1ByteTxRx(front, i, MODE))
            check(res, err, f"read mode {i}")
            out["modes"][i] = m

    # Velocity mode.
    set_mode([1, 2], 1)
    for i in (1, 2):
        check(*patient(lambda: ph.write4ByteTxRx(front, i, GOAL_VELOCITY, 15)), f"goal velocity {i}")
    def settle(key, near, within, count):
        # Poll until `count` reads in a row are within `within` of `near` (the simulator
        # keeps real time only as well as the machine lets it), up to 5 s; keep those.
        run, t0 = [], time.time()
        while len(run) < count and time.time() - t0 < 5.0:
            v = [read2(1, PRESENT_VELOCITY), read2(2, PRESENT_VELOCITY)]
            run = run + [v] if all(abs(x - near) <= within for x in v) else []
            time.sleep(0.02)
        out[key] = run
        out[key + "_wait"] = time.time() - t0

    settle("velocity", 15, 1, 10)
    for i in (1, 2):
        check(*patient(lambda: ph.write4ByteTxRx(front, i, GOAL_VELOCITY, 0)), f"stop {i}")
    settle("velocity_after_stop", 0, 1, 5)

    # Current-based position mode.
    set_mode([7, 8], 5)
    start = read2(7, PRESENT_POSITION)
    goal = start + round(0.6 * 4096 / (2 * math.pi))
    for i in (7, 8):
        check(*patient(lambda: ph.write2ByteTxRx(front, i, GOAL_CURRENT, 5)), f"goal current {i}")
    for i in (7, 8):
        check(*patient(lambda: ph.write4ByteTxRx(front, i, GOAL_POSITION, goal)), f"goal {i}")
    out["current_goal"] = goal
    out["current_start"] = start
    def state(i):
        # Present Current, Velocity and Position (126-135, contiguous) in one exchange:
        # the three of one instant, however long the machine makes the client wait
        # between exchanges (read apart, a fast shoulder's position ran ahead of its
        # velocity on a loaded machine).
        data, res, err = patient(lambda: ph.readTxRx(front, i, PRESENT_CURRENT, 10))
        check(res, err, f"read {PRESENT_CURRENT}-{PRESENT_CURRENT + 9} of {i}")
        le = lambda b: sum(x << (8 * k) for k, x in enumerate(b))
        return signed(le(data[0:2]), 16), signed(le(data[2:6]), 32), signed(le(data[6:10]), 32)

    assert PRESENT_VELOCITY == PRESENT_CURRENT + 2 and PRESENT_POSITION == PRESENT_CURRENT + 6
    for _ in range(12):
        current7, velocity7, position7 = state(7)
        out["current"].append([current7, read2(8, PRESENT_CURRENT), velocity7, position7])
        time.sleep(0.03)
    for port in ports:
        port.closePort()
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
