"""ROBOTIS's own Dynamixel SDK (PyPI `dynamixel-sdk`) as the master of `spinal fake-dynamixel`.

Usage: python dynamixel_sdk_check.py DEVICE

The bus (tests/runtime/dynamixel_link.rs starts it): XM430-W350s with IDs 1 and 2, an XL430-W250
with ID 3, servo 2 reporting an overload from 2.0 s after the first packet, servo 3 sending
corrupt status packets from 2.0 s. Prints one `ok ...` line per check; any failure raises.
"""

import sys
import time

from dynamixel_sdk import (
    COMM_RX_CORRUPT,
    COMM_RX_TIMEOUT,
    COMM_SUCCESS,
    GroupSyncRead,
    GroupSyncWrite,
    PacketHandler,
    PortHandler,
)

TORQUE_ENABLE, OPERATING_MODE, HARDWARE_ERROR = 64, 11, 70
GOAL_POSITION, PRESENT_BLOCK, PRESENT_POSITION = 116, 126, 132
ERRNUM_ACCESS, ERRNUM_DATA_RANGE, ERRBIT_ALERT = 7, 4, 0x80


def check(cond, what):
    if not cond:
        raise AssertionError(what)
    print("ok", what)


port = PortHandler(sys.argv[1])
check(port.openPort(), "the SDK opens the bus")
check(port.setBaudRate(1000000), "at 1 Mbit/s")
t_start = time.monotonic()
ph = PacketHandler(2.0)

# Ping: model numbers from each servo's control table; an absent ID times out.
for dxl_id, model in [(1, 1020), (2, 1020), (3, 1060)]:
    number, result, error = ph.ping(port, dxl_id)
    check(result == COMM_SUCCESS and error == 0 and number == model, f"ping {dxl_id} -> model {number}")
_, result, _ = ph.ping(port, 9)
check(result == COMM_RX_TIMEOUT, "ping of an absent ID times out")

# Read and write: operating mode (EEPROM) with torque off, then an access error with it on.
for dxl_id in (1, 2, 3):
    result, error = ph.write1ByteTxRx(port, dxl_id, TORQUE_ENABLE, 0)
    check(result == COMM_SUCCESS and error == 0, f"torque off {dxl_id}")
    result, error = ph.write1ByteTxRx(port, dxl_id, OPERATING_MODE, 3)
    check(result == COMM_SUCCESS and error == 0, f"position mode {dxl_id}")
    mode, result, error = ph.read1ByteTxRx(port, dxl_id, OPERATING_MODE)
    check(result == COMM_SUCCESS and mode == 3, f"mode of {dxl_id} reads back {mode}")
    result, error = ph.write1ByteTxRx(port, dxl_id, TORQUE_ENABLE, 1)
    check(result == COMM_SUCCESS and error == 0, f"torque on {dxl_id}")
result, error = ph.write1ByteTxRx(port, 1, OPERATING_MODE, 1)
check(result == COMM_SUCCESS and error == ERRNUM_ACCESS, "an EEPROM write with torque on is an access error")
result, error = ph.write1ByteTxRx(port, 1, TORQUE_ENABLE, 7)
check(result == COMM_SUCCESS and error == ERRNUM_DATA_RANGE, "torque enable 7 is a data range error")
result, error = ph.write1ByteTxRx(port, 3, TORQUE_ENABLE, 0)
result, error = ph.write1ByteTxRx(port, 3, OPERATING_MODE, 0)
check(error == ERRNUM_DATA_RANGE, "an XL430 has no current mode (data range error)")
ph.write1ByteTxRx(port, 3, OPERATING_MODE, 3)
ph.write1ByteTxRx(port, 3, TORQUE_ENABLE, 1)

# Sync write of goal positions, then a sync read: every position settles at its goal.
goals = {1: 3072, 2: 1024, 3: 2500}
sw = GroupSyncWrite(port, ph, GOAL_POSITION, 4)
for dxl_id, g in goals.items():
    check(sw.addParam(dxl_id, list(int(g).to_bytes(4, "little"))), f"sync write param {dxl_id}")
check(sw.txPacket() == COMM_SUCCESS, "sync write sent")
time.sleep(0.8)
sr = GroupSyncRead(port, ph, PRESENT_POSITION, 4)
for dxl_id in goals:
    sr.addParam(dxl_id)
check(sr.txRxPacket() == COMM_SUCCESS, "sync read of present positions")
for dxl_id, g in goals.items():
    check(sr.isAvailable(dxl_id, PRESENT_POSITION, 4), f"sync read data of {dxl_id}")
    pos = sr.getData(dxl_id, PRESENT_POSITION, 4)
    check(abs(pos - g) <= 2, f"servo {dxl_id} settled at {pos} (goal {g})")
# The 10-byte block Spinal reads each tick (current, velocity, position).
block = GroupSyncRead(port, ph, PRESENT_BLOCK, 10)
for dxl_id in goals:
    block.addParam(dxl_id)
check(block.txRxPacket() == COMM_SUCCESS, "sync read of the present block")
for dxl_id, g in goals.items():
    pos = block.getData(dxl_id, PRESENT_POSITION, 4)
    check(abs(pos - g) <= 2, f"block position of {dxl_id} is {pos}")
pos, result, error = ph.read4ByteTxRx(port, 1, PRESENT_POSITION)
check(result == COMM_SUCCESS and abs(pos - 3072) <= 2, f"read4Byte of servo 1: {pos}")

# Error bits: after 2.0 s servo 2 latches an overload, servo 3 corrupts its CRCs.
time.sleep(max(0.0, 2.2 - (time.monotonic() - t_start)))
hw, result, error = ph.read1ByteTxRx(port, 2, HARDWARE_ERROR)
check(result == COMM_SUCCESS and error & ERRBIT_ALERT, "servo 2's status packets carry the alert bit")
check(hw == 0x20, f"servo 2's Hardware Error Status is overload (0x{hw:02x})")
check("Hardware error" in ph.getRxPacketError(error), "the SDK names it a hardware error")
torque, result, error = ph.read1ByteTxRx(port, 2, TORQUE_ENABLE)
check(result == COMM_SUCCESS and torque == 0, "the overloaded servo turned its torque off")
_, result, _ = ph.read4ByteTxRx(port, 3, PRESENT_POSITION)
check(result == COMM_RX_CORRUPT, f"a corrupt status packet is COMM_RX_CORRUPT ({ph.getTxRxResult(result)})")
_, result, error = ph.read4ByteTxRx(port, 1, PRESENT_POSITION)
check(result == COMM_SUCCESS and error == 0, "servo 1 is unaffected")
port.closePort()
print("all SDK checks passed")
