#!/usr/bin/env python3
"""Writes the generated part of the seed corpora in tests/fuzz/corpus/:
the binary inputs of fuzz_can_devices and fuzz_command_validator (their record layouts are
documented at the top of the harnesses) and copies of the shipped config/*.dbc, config/*.toml
and config/scenarios/*.toml ("shipped-*"), variants of the shipped configs ("derived-*") and
the codec cross-check DBC ("test-*"). Hand-written text seeds and the inputs of past
findings ("finding-*") live beside them and are left alone. Rerun after changing config/:

    python3 tests/fuzz/make_seeds.py
"""
import math
import re
import pathlib
import shutil
import struct

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent
CORPUS = HERE / "corpus"

# ---- fuzz_can_devices: byte 0 = variant, then 14-byte records ----------------------------------
EXT, RTR, ERR, TX = 0x10, 0x20, 0x40, 0x80


def rec(can_id, data=b"", flags=0, dlc=None, dt_ms=1):
    data = bytes(data)
    n = len(data) if dlc is None else dlc
    return bytes([flags | (n & 0x0F)]) + struct.pack("<I", can_id) + data.ljust(8, b"\0")[:8] + bytes([dt_ms])


def tx(which, value, extra=0, dt_ms=1):
    """A transmit record: which 0 valve (value V), 1 sections (mask), 2 PDO (bar), 3 speed (m/s)."""
    payload = struct.pack("<H", value) if which == 1 else struct.pack("<d", value)
    return rec(which | extra, payload, flags=TX, dlc=0, dt_ms=dt_ms)


def speed(pgn_id, mps, direction=1, raw=None):
    v = int(round(abs(mps) / 0.001)) if raw is None else raw
    d = bytearray(b"\xff" * 8)
    d[0:2] = struct.pack("<H", v)
    d[2:6] = struct.pack("<I", 12345)
    d[7] = 0xFC | direction
    return rec(pgn_id, d, flags=EXT)


WHEEL, GROUND, MACHINE = 0x0CFE48F0, 0x0CFE49F0, 0x0CF022F0
RIG_STATUS = 0x18FF2080


def status_bytes(volts, enabled=1, fault=0, timeout=0, alive=0, code=0):
    flags = enabled | (fault << 1) | (timeout << 2) | (alive << 4)
    return struct.pack("<hBB", int(round(volts / 0.001)), flags, code)


def traffic(node, pdo):
    """node: COB-ID bases; pdo: payload of a good transducer PDO."""
    return [
        rec(node["hb_p"], b"\x05"), rec(node["hb_v"], b"\x05"), rec(node["hb_s"], b"\x05"),
        rec(node["pdo"], pdo), speed(WHEEL, 2.5), speed(GROUND, 2.4), speed(MACHINE, 2.5),
        rec(node["vstat"], status_bytes(3.3, alive=1)), rec(node["sfb"], b"\x0f" + b"\0" * 7),
        rec(RIG_STATUS, struct.pack("<HHHH", 3000, 2990, 2000, 0x0012), flags=EXT),
        rec(node["pdo"], pdo, dt_ms=30), speed(MACHINE, 1.0, direction=0, ), rec(node["sfb"], b"\x0e" + b"\0" * 7),
    ]


def bad_traffic(node, pdo_nan, pdo_high):
    return [
        rec(node["pdo"], pdo_nan), rec(node["pdo"], pdo_high), rec(node["pdo"], b"\0\0"),  # NaN, range, DLC
        rec(node["pdo"], b"", flags=RTR, dlc=4), rec(node["hb_p"], b"\x03"),                 # RTR, bad NMT
        speed(WHEEL, 0, raw=0xFE00), speed(GROUND, 0, raw=0xFF00), speed(MACHINE, 0, raw=0xFB00),
        speed(WHEEL, 1.0, direction=2), speed(WHEEL & ~0xFF | 0x26, 3.0), speed(GROUND, 70.0, raw=0xFAFF),
        rec(node["vstat"], status_bytes(30.0)), rec(node["vstat"], b"\0\0"), rec(node["sfb"], b"\xff" * 8),
        rec(node["sfb"], b"\x01"), rec(node["sfb"], b"\x0f\x00"), rec(0x40, b"\0" * 8, flags=ERR), rec(0x04, b"\x00\x30" + b"\0" * 6, flags=ERR),
        rec(0x104, b"\x00\x40" + b"\0" * 6, flags=ERR), rec(0x08, b"\0" * 8, flags=ERR),
        rec(RIG_STATUS, b"\xff" * 8, flags=EXT), rec(RIG_STATUS, b"\xff" * 4, flags=EXT),
        rec(0x7FF, b"\xaa" * 8, dlc=15), rec(0x1FFFFFFF, b"\x55" * 8, flags=EXT, dt_ms=255),
    ]


def commands():
    return [
        tx(0, 3.3, extra=4), tx(0, -12.0, extra=4), tx(0, float("nan"), extra=4), tx(0, 100.0), tx(0, 24.0, extra=4),
        tx(1, 0x000F), tx(1, 0xFFFF), tx(1, 0),
        tx(2, 2.5), tx(2, -0.3), tx(2, 1e9), tx(2, 15.99),
        tx(3, 1.5), tx(3, -1.0, extra=4), tx(3, 70.0, extra=8), tx(3, 0.0, extra=8),
    ]


RIG_A = dict(pdo=0x190, hb_p=0x710, vstat=0x1A0, hb_v=0x720, sfb=0x1B0, hb_s=0x730)
REBASED = dict(pdo=0x191, hb_p=0x711, vstat=0x185, hb_v=0x705, sfb=0x1FF, hb_s=0x77F)
F32 = lambda x: struct.pack("<f", x)  # noqa: E731
I32 = lambda bar: struct.pack("<i", int(round(bar / 0.01)))  # noqa: E731

DEVICES = {
    "rig-a-traffic.bin": bytes([0]) + b"".join(traffic(RIG_A, F32(3.0))),
    "rig-a-bad.bin": bytes([0]) + b"".join(bad_traffic(RIG_A, b"\x00\x00\xc0\x7f", F32(50.0))),
    "rig-a-commands.bin": bytes([0]) + b"".join(commands()),
    "rig-b-traffic.bin": bytes([1]) + b"".join(traffic(RIG_A, I32(9.0))),
    "rig-b-bad.bin": bytes([1]) + b"".join(bad_traffic(RIG_A, b"\xff\xff\xff\x7f", I32(30.0))),
    "rig-b-commands.bin": bytes([1]) + b"".join(commands()),
    "rebased-traffic.bin": bytes([2]) + b"".join(traffic(REBASED, struct.pack("<i", 25))
                                                 + [speed(WHEEL & ~0xFF | 0x26, 2.0), speed(MACHINE & ~0xFF | 0x11, 2.0)]),
    "rebased-bad.bin": bytes([2]) + b"".join(bad_traffic(REBASED, b"\xff\xff\xff\x7f", struct.pack("<i", -1))),
    "rebased-commands.bin": bytes([2]) + b"".join(commands()),
    "defaults-traffic.bin": bytes([3]) + b"".join(traffic(RIG_A, F32(3.0)) + commands()),
}

# ---- fuzz_command_validator: byte 0 = limits, then 45-byte commands ------------------------------
KINDS = dict(TargetRate=0, SprayOnOff=1, SelectController=2, ManualPressure=3, AutoRate=4, Sections=5)


def cmd(kind, value=0.0, mask=0, name=b"", seq=1, sample=False):
    k = KINDS[kind] if isinstance(kind, str) else kind
    return struct.pack("<iB", k, 1 if sample else 0) + struct.pack("<IdI", seq, value, mask) + bytes(name).ljust(24, b"\0")[:24]


def cmd_set(sample):
    return b"".join([
        cmd("TargetRate", 200.0, sample=sample), cmd("TargetRate", 900.0, sample=sample),
        cmd("TargetRate", float("nan"), sample=sample), cmd("SprayOnOff", 1.0, sample=sample),
        cmd("SprayOnOff", 0.5, sample=sample), cmd("SelectController", name=b"smc2", sample=sample),
        cmd("SelectController", name=b"pi", sample=sample), cmd("SelectController", name=b"x" * 24, sample=sample),
        cmd("SelectController", name=b"", sample=sample), cmd("ManualPressure", 3.0, sample=sample),
        cmd("ManualPressure", 7.5, sample=sample), cmd("ManualPressure", float("-inf"), sample=sample),
        cmd("AutoRate", 0.0, sample=sample), cmd("Sections", mask=0x0F, sample=sample),
        cmd("Sections", mask=0xFFFFFFFF, sample=sample), cmd(6, 1.0, sample=sample), cmd(255, 1.0),
        cmd(-1, 1.0, sample=True), cmd(0x10000, 1.0, sample=True),
    ])


def limits(lo, hi, pmin, pmax, hard, sections, names):
    out = struct.pack("<ddddd", lo, hi, pmin, pmax, hard) + bytes([sections, len(names)])
    for n in names:
        out += bytes([len(n)]) + n
    return out


COMMANDS = {
    "rig-a-direct.bin": bytes([0]) + cmd_set(False),
    "rig-a-samples.bin": bytes([0]) + cmd_set(True),
    "rig-b-direct.bin": bytes([1]) + cmd_set(False),
    "custom-limits.bin": bytes([2]) + limits(20, 600, 1, 6, 6.9, 32, [b"smc2", b"pi"]) + cmd_set(False),
    "custom-limits-samples.bin": bytes([2]) + limits(1, 2, 0, 10, 10, 0, [b"pid"]) + cmd_set(True),
    "bad-limits.bin": bytes([2]) + limits(600, 20, 1, 6, 6.9, 4, [b"pi"]) + cmd_set(False),
    "bad-limits-nan.bin": bytes([2]) + limits(math.nan, 600, 1, 6, 6.9, 40, [b""]),
}


def derived_configs():
    """Variants of the shipped configs: --set lines ("#set k=v" comments), one broken key each."""
    a = (ROOT / "config" / "rig-a.toml").read_text()
    b = (ROOT / "config" / "rig-b.toml").read_text()

    def sub(text, old, new):
        assert old in text, old
        return text.replace(old, new, 1)

    return {
        "derived-overrides-rig-a.toml": ("#set controller.active=pi\n#set can.pressure.node_id=16\n"
                                         "#set dds.enabled=true\n#set supervisor.section_monitor_mask=0x3\n"
                                         "#set rig.name=field\n" + a).encode(),
        "derived-bad-law-rig-b.toml": ('#set controller.active="smc2"\n#set can.speed.sources=["machine", "wheel"]\n'
                                       "#set loop.rate_hz = 250\n" + b).encode(),
        "derived-unknown-key.toml": sub(a, "\nk_m_deg_per_vs = 1.71 ", "\nk_m_deg_per_vs_typo = 1.71").encode(),
        "derived-wrong-type.toml": sub(a, "\nrate_hz = 1000 ", '\nrate_hz = "fast"').encode(),
        "derived-missing-dbc.toml": sub(a, 'dbc = "rig-a.dbc"', 'dbc = "no-such.dbc"').encode(),
    }


def rig_config_dict():
    """rig_config.dict: every key and table of the shipped configs, their string values, TOML bits."""
    tokens = {"#set ", "true", "false", "nan", "inf", "-inf", "1e308", "-1", "0x7FFFFFFFFFFFFFFF",
              '""', "[]", "[[", "]]", "{ }", '"""', "'''", "1979-05-27",
              # TOML key syntax the shipped files do not use: quoted, literal and dotted keys
              '"k" = ', "'k' = ", "a.b = ", '"a.b" = ', '[a."b"]', "\\u0000", "\\U0001F600"}
    for f in sorted((ROOT / "config").glob("*.toml")):
        for line in f.read_text().splitlines():
            if m := re.match(r"\s*(\[\[?[\w.]+\]\]?)", line):
                tokens.add(m.group(1))
                tokens.update(m.group(1).strip("[]").split("."))
            elif m := re.match(r"\s*([\w-]+)\s*=\s*(\"[^\"]*\")?", line):
                tokens.add(m.group(1))
                if m.group(2) and len(m.group(2)) <= 40:
                    tokens.add(m.group(2))

    def esc(t):
        return "".join(c if 32 <= ord(c) < 127 and c not in '"\\' else "\\x%02x" % ord(c) for c in t)

    lines = ["# Generated by make_seeds.py from config/*.toml: keys, tables, string values"]
    lines += ['"%s"' % esc(t) for t in sorted(tokens)]
    (HERE / "rig_config.dict").write_text("\n".join(lines) + "\n")


def write(dirname, files):
    d = CORPUS / dirname
    d.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        (d / name).write_bytes(data)


def copy(dirname, sources, prefix="shipped-"):
    d = CORPUS / dirname
    d.mkdir(parents=True, exist_ok=True)
    for s in sources:
        shutil.copyfile(s, d / (prefix + s.name))


if __name__ == "__main__":
    write("can_devices", DEVICES)
    write("command_validator", COMMANDS)
    copy("dbc_parser", sorted((ROOT / "config").glob("*.dbc")))
    # Motorola, signed, float32/64, extended and multiplexed signals the rig DBCs lack.
    copy("dbc_parser", [ROOT / "tests" / "dbc_canmatrix" / "codec_cross_check.dbc"], prefix="test-")
    copy("rig_config", sorted((ROOT / "config").glob("*.toml")))
    write("rig_config", derived_configs())
    rig_config_dict()
    copy("scenario_toml", sorted((ROOT / "config" / "scenarios").glob("*.toml")))
    total = sum(f.stat().st_size for f in CORPUS.rglob("*") if f.is_file())
    print(f"make_seeds: corpus now {total} bytes")
