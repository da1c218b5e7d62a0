"""MAVLink connections (pymavlink) and MAVLink 2 signing.

Connection strings are pymavlink's: ``udpin:HOST:PORT`` (listen),
``udpout:HOST:PORT`` (send first), ``tcp:HOST:PORT``, ``tcpin:HOST:PORT``, a
serial device ``/dev/ttyACM0`` with ``baud``. MAVLink 2 is always used (the
MAVLINK20 environment variable is set before pymavlink loads its dialect), so
that messages can be signed.

Signing (off by default): the 32-byte secret key is read from a file holding
64 hex digits (or the 32 raw bytes); outgoing messages are signed; incoming
unsigned messages are accepted only when ``allow_unsigned`` (a wrong
signature is always rejected).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402


def read_key(path: Path) -> bytes:
    data = Path(path).read_bytes()
    text = data.strip()
    try:
        key = bytes.fromhex(text.decode()) if len(text) == 64 else data
    except (UnicodeDecodeError, ValueError) as err:
        raise ValueError(f"{path}: a signing key is 64 hex digits or 32 raw bytes") from err
    if len(key) != 32:
        raise ValueError(f"{path}: a signing key is 64 hex digits or 32 raw bytes, got {len(data)} bytes")
    return key


def setup_signing(mav: mavlink.MAVLink, key: bytes, allow_unsigned: bool = False, link_id: int = 0) -> None:
    """Sign outgoing messages with ``key``; reject unsigned incoming ones unless ``allow_unsigned``."""
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    mav.signing.allow_unsigned_callback = (lambda _mav, _msg_id: True) if allow_unsigned else None
    mav.signing.link_id = link_id
    epoch_2015 = 1420070400  # MAVLink signing timestamps count 10 µs since 2015-01-01
    mav.signing.timestamp = int((max(time.time(), epoch_2015) - epoch_2015) * 1e5)


def open_link(url: str, source_system: int, source_component: int, baud: int = 57600,
              key_file: Path | None = None, allow_unsigned: bool = False):
    """A pymavlink connection in MAVLink 2, signed if a key file is given."""
    conn = mavutil.mavlink_connection(url, baud=baud, source_system=source_system,
                                      source_component=source_component, dialect="ardupilotmega",
                                      autoreconnect=True)
    conn.mav.robust_parsing = True  # malformed bytes become BAD_DATA messages, not exceptions
    if key_file is not None:
        setup_signing(conn.mav, read_key(key_file), allow_unsigned)
    return conn


def receive_all(conn, limit: int = 200) -> list:
    """Every message waiting on the connection (non-blocking)."""
    out = []
    for _ in range(limit):
        try:
            msg = conn.recv_msg()
        except (mavlink.MAVError, OSError, ConnectionError):
            continue
        if msg is None:
            break
        out.append(msg)
    return out
