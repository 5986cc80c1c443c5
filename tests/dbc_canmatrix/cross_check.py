#!/usr/bin/python3
"""Cross-check the C++ DBC codec (dbc_codec_tool) against python3-canmatrix, both directions.

A: random physical values -> C++ encode -> canmatrix decode -> raw value compared.
B: random raw values -> canmatrix encode -> C++ decode -> raw-equivalent value compared.
Values are compared in raw units with a tolerance of half a bit (half an ULP for floats).
Prints the mismatch count; exits non-zero on any mismatch or tool error.
Run with Debian's /usr/bin/python3 (python3-canmatrix).
"""
import argparse
import logging
import math
import random
import struct
import subprocess
import sys

logging.disable(logging.CRITICAL)  # canmatrix logs "format not supported" notes on import
import canmatrix.formats  # noqa: E402


def half_bit(sig, x):
    """Half of one raw step at raw value x."""
    if sig.is_float:
        _, e = math.frexp(x if x != 0 else 1e-300)
        mant_bits = 24 if sig.size == 32 else 53
        return 0.5 * math.ldexp(1.0, e - mant_bits) + 1e-300
    return 0.5


def to_float32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


class SignalSpace:
    """Raw and physical range of one canmatrix signal, as floats and ints."""

    def __init__(self, sig):
        self.sig = sig
        self.factor = float(sig.factor)
        self.offset = float(sig.offset)
        self.min = float(sig.min)
        self.max = float(sig.max)
        self.has_range = self.min < self.max
        if sig.is_float:
            lo, hi = (self.min, self.max) if self.has_range else (-1e6, 1e6)
            self.raw_lo, self.raw_hi = sorted(((lo - self.offset) / self.factor, (hi - self.offset) / self.factor))
        else:
            rlo = -(1 << (sig.size - 1)) if sig.is_signed else 0
            rhi = (1 << (sig.size - 1)) - 1 if sig.is_signed else (1 << sig.size) - 1
            if self.has_range:
                r1 = (self.min - self.offset) / self.factor
                r2 = (self.max - self.offset) / self.factor
                rlo = max(rlo, math.ceil(min(r1, r2) - 1e-9))
                rhi = min(rhi, math.floor(max(r1, r2) + 1e-9))
            self.raw_lo, self.raw_hi = rlo, rhi

    def random_raw(self, rng):
        if self.sig.is_float:
            x = rng.uniform(self.raw_lo, self.raw_hi)
            return to_float32(x) if self.sig.size == 32 else x
        p = rng.random()
        if p < 0.04:
            return self.raw_lo
        if p < 0.08:
            return self.raw_hi
        if p < 0.10 and self.raw_lo <= 0 <= self.raw_hi:
            return 0
        return rng.randint(self.raw_lo, self.raw_hi)

    def random_phys(self, rng):
        """A physical value near a random raw step (jitter < half a bit exercises rounding)."""
        if self.sig.is_float:
            return self.offset + rng.uniform(self.raw_lo, self.raw_hi) * self.factor
        r = self.random_raw(rng)
        phys = self.offset + (r + rng.uniform(-0.45, 0.45)) * self.factor
        if self.has_range:
            phys = min(max(phys, self.min), self.max)
        return phys

    def raw_of(self, phys):
        return (phys - self.offset) / self.factor


def groups_of(frame):
    """Signal sets that can be in one frame: all signals, or one per multiplexer value."""
    if not frame.is_multiplexed:
        return [(None, list(frame.signals))]
    mux = next(s for s in frame.signals if s.multiplex == "Multiplexor")
    common = [s for s in frame.signals if s.multiplex is None]
    values = sorted({s.multiplex for s in frame.signals if isinstance(s.multiplex, int)})
    return [(v, [mux] + common + [s for s in frame.signals if s.multiplex == v]) for v in values]


def check_file(path, tool, frames_per_group, rng, report):
    db = canmatrix.formats.loadp_flat(path)
    requests, checks = [], []
    for frame in db.frames:
        for mux_value, signals in groups_of(frame):
            spaces = [SignalSpace(s) for s in signals]
            for _ in range(frames_per_group):
                # A: physical values -> C++ encode.
                phys = {}
                for sp in spaces:
                    if mux_value is not None and sp.sig.multiplex == "Multiplexor":
                        phys[sp.sig.name] = float(mux_value)
                    else:
                        phys[sp.sig.name] = sp.random_phys(rng)
                requests.append("E %s %s" % (frame.name, " ".join("%s=%r" % kv for kv in phys.items())))
                checks.append(("A", frame, spaces, phys))
                # B: raw values -> canmatrix encode -> C++ decode.
                raw = {}
                for sp in spaces:
                    if mux_value is not None and sp.sig.multiplex == "Multiplexor":
                        raw[sp.sig.name] = mux_value
                    else:
                        raw[sp.sig.name] = sp.random_raw(rng)
                data = bytes(frame.encode(raw))
                requests.append("D %s %s" % (frame.name, data.hex().upper()))
                checks.append(("B", frame, spaces, raw))

    proc = subprocess.run([tool, path], input="\n".join(requests) + "\n", capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        report["errors"] += 1
        print("%s: tool failed: %s" % (path, proc.stderr.strip()))
        return
    replies = proc.stdout.splitlines()
    if len(replies) != len(requests):
        report["errors"] += 1
        print("%s: %d replies to %d requests" % (path, len(replies), len(requests)))
        return

    for req, reply, (direction, frame, spaces, values) in zip(requests, replies, checks):
        if not reply.startswith("OK"):
            report["errors"] += 1
            print("ERR %s -> %s" % (req, reply))
            continue
        if direction == "A":
            data = bytes.fromhex(reply[3:])
            decoded = frame.decode(bytearray(data))
            for sp in spaces:
                expected = sp.raw_of(values[sp.sig.name])
                got = float(decoded[sp.sig.name].raw_value)
                report["values_a"] += 1
                key = (path, frame.name, sp.sig.name, "A")
                report["per_signal"][key] = report["per_signal"].get(key, 0) + 1
                if abs(got - expected) > half_bit(sp.sig, expected) * (1 + 1e-9) + 1e-9 * (not sp.sig.is_float):
                    report["mismatches"] += 1
                    if report["mismatches"] <= 10:
                        print("A mismatch %s.%s: phys %r -> raw %r, canmatrix raw %r (frame %s)"
                              % (frame.name, sp.sig.name, values[sp.sig.name], expected, got, data.hex()))
        else:
            got_phys = dict(kv.split("=", 1) for kv in reply.split()[1:])
            for sp in spaces:
                expected = float(values[sp.sig.name])
                report["values_b"] += 1
                key = (path, frame.name, sp.sig.name, "B")
                report["per_signal"][key] = report["per_signal"].get(key, 0) + 1
                if sp.sig.name not in got_phys:
                    report["mismatches"] += 1
                    print("B missing %s.%s in %r" % (frame.name, sp.sig.name, reply))
                    continue
                got = sp.raw_of(float(got_phys[sp.sig.name]))
                tol = half_bit(sp.sig, expected) * (1 + 1e-9) + 1e-9 * max(1.0, abs(expected))
                if abs(got - expected) > tol:
                    report["mismatches"] += 1
                    if report["mismatches"] <= 10:
                        print("B mismatch %s.%s: raw %r, C++ raw-equivalent %r (%s)"
                              % (frame.name, sp.sig.name, expected, got, req))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--tool", required=True, help="path of dbc_codec_tool")
    ap.add_argument("--frames-per-group", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=20240611)
    ap.add_argument("--min-values", type=int, default=10000,
                    help="per signal and per direction, on every signal of every file")
    ap.add_argument("dbc", nargs="+")
    args = ap.parse_args()

    rng = random.Random(args.seed)
    report = {"values_a": 0, "values_b": 0, "mismatches": 0, "errors": 0, "per_signal": {}}
    for path in args.dbc:
        check_file(path, args.tool, args.frames_per_group, rng, report)
    print("values C++->canmatrix: %d, canmatrix->C++: %d, mismatches: %d, errors: %d"
          % (report["values_a"], report["values_b"], report["mismatches"], report["errors"]))
    per = report["per_signal"]
    fewest = min(per.items(), key=lambda kv: kv[1]) if per else (("-", "-", "-", "-"), 0)
    print("signals checked: %d (both directions), fewest values on one signal: %d (%s.%s, %s)"
          % (len(per) // 2, fewest[1], fewest[0][1], fewest[0][2], fewest[0][3]))
    if fewest[1] < args.min_values:
        print("too few values drawn (need %d per signal and direction)" % args.min_values)
        return 1
    return 0 if report["mismatches"] == 0 and report["errors"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
