"""What chimney's official-SDK clients share (sdk_client.py, sdk_modes.py, sdk_bridge.py):
control-table addresses, opening the buses' ptys, and holding every joint where it is
(Goal Position = Present Position, torque on)."""
from dynamixel_sdk import COMM_RX_TIMEOUT, COMM_SUCCESS, GroupSyncRead, GroupSyncWrite, PacketHandler, PortHandler

MODE, TORQUE, GOAL_CURRENT, GOAL_VELOCITY, GOAL_POSITION = 11, 64, 102, 104, 116
PRESENT_CURRENT, PRESENT_VELOCITY, PRESENT_POSITION = 126, 128, 132


def signed(v, bits):
    return v - (1 << bits) if v >= 1 << (bits - 1) else v


def check(res, err, what):
    assert res == COMM_SUCCESS and err == 0, f"{what}: result {res}, error {err}"


def patient(txrx, tries=3):
    """`txrx()` (a read's `(value, result, error)` or a write's `(result, error)`) again
    after a status that did not come
    in time (COMM_RX_TIMEOUT), up to `tries` times in all, as a controller on a busy bus
    retries: the emulated bus keeps real time only as well as the machine lets it, and a
    loaded machine (the whole suite on two cores) can miss the SDK's 34 ms timeout. Any
    other failure is returned at once."""
    for _ in range(tries - 1):
        out = txrx()
        if out[-2] != COMM_RX_TIMEOUT:
            return out
    return txrx()


def open_buses(paths, baud):
    """Protocol 2.0 and a port per pty, at `baud`."""
    ph = PacketHandler(2.0)
    ports = []
    for p in paths:
        port = PortHandler(p)
        assert port.openPort(), f"cannot open {p}"
        assert port.setBaudRate(baud)
        ports.append(port)
    return ph, ports


def hold_where_they_are(ph, port, ids):
    """Every servo in `ids` holds its present position, torque on; returns the positions."""
    g = GroupSyncRead(port, ph, PRESENT_POSITION, 4)
    for i in ids:
        g.addParam(i)
    assert g.txRxPacket() == COMM_SUCCESS
    here = {i: signed(g.getData(i, PRESENT_POSITION, 4), 32) for i in ids}
    for addr, size, value in ((GOAL_POSITION, 4, lambda i: here[i]), (TORQUE, 1, lambda i: 1)):
        w = GroupSyncWrite(port, ph, addr, size)
        for i in ids:
            w.addParam(i, list(int(value(i)).to_bytes(size, "little", signed=True)))
        assert w.txPacket() == COMM_SUCCESS
    return here
