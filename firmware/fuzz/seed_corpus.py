"""Writes the fuzzers' seed corpora from the shared vectors: the protocol's datagrams, a few
NMEA sentences, and the IMU stream of tests/vectors/imu_fusion.json as the compass fuzzer
reads bytes (the EEPROM block, then per sample each chip's six register bytes and an answer
byte, and a speed byte).

    python firmware/fuzz/seed_corpus.py OUT_DIR    -> OUT_DIR/{protocol,nmea,compass}/*

Inputs that once found a bug stay in firmware/fuzz/regressions/ (named protocol-*, nmea-* or
compass-*) and join their corpus.
"""

import json
import struct
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
NMEA = [
    "$GPRMC,120000.00,A,5740.452000,N,01150.310000,E,9.72,123.4,131226,,,A*62\r\n",
    "$GPGGA,120000,3354.000006,S,01830.000000,W,1,08,0.9,1.0,M,0.0,M,,*73\r\n",
    "$HCHDT,359.6,T*20\r\n",
    "$GPRMC,120000.00,V,,,,,,,131226,,,N*7B\r\n",
    "$GPGGA,120000,5740.452000,N,01150.310000,E,1,10,0.9,0.0,M,0.0,M,,*7B\r\n",
    "$GPVTG,123.4,T,,M,9.72,N,18.00,K,A*3C\r\n",
]


def main(out: Path) -> None:
    vectors = json.loads((ROOT / "tests" / "vectors" / "arduino_protocol.json").read_text())
    (out / "protocol").mkdir(parents=True, exist_ok=True)
    (out / "nmea").mkdir(parents=True, exist_ok=True)
    for k, v in enumerate(vectors["parse"]):
        d = bytes.fromhex(v["datagram_hex"]) if "datagram_hex" in v else v["datagram"].encode()
        (out / "protocol" / f"vector{k:03d}").write_bytes(d)
    for k, s in enumerate(NMEA):
        (out / "nmea" / f"sentence{k}").write_bytes(s.encode("ascii"))
    imu = json.loads((ROOT / "tests" / "vectors" / "imu_fusion.json").read_text())
    (out / "compass").mkdir(parents=True, exist_ok=True)
    stream = bytearray(bytes.fromhex(imu["eeprom_hex"]))
    for sample in imu["samples"][:200]:
        c = sample["counts"] or [0] * 9
        stream += b"".join(struct.pack("<h", v) for v in c[0:3]) + b"\x01"
        stream += b"".join(struct.pack(">h", v) for v in c[3:6]) + b"\x01"
        stream += b"".join(struct.pack(">h", v) for v in c[6:9]) + b"\x01" + b"\x50"
    (out / "compass" / "stream").write_bytes(bytes(stream))
    for found in sorted((ROOT / "firmware" / "fuzz" / "regressions").iterdir()):
        (out / found.name.split("-")[0] / found.name).write_bytes(found.read_bytes())


if __name__ == "__main__":
    main(Path(sys.argv[1]))
