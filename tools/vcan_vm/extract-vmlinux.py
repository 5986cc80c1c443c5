#!/usr/bin/env python3
"""Extract the uncompressed ELF vmlinux from an x86 bzImage (vmlinuz).

qemu boots the ELF through its PVH entry in about 2 s instead of about 5 s for the
bzImage (platform.md). Hand-written because Debian ships no extract-vmlinux script in a
package we install; stdlib only, so any python3 works.

The bzImage setup header says where the compressed payload lies (boot protocol >= 2.08:
payload_offset at 0x248, payload_length at 0x24c, relative to the protected-mode code at
(setup_sects + 1) * 512). Debian 12 builds with CONFIG_KERNEL_XZ; gzip, bzip2, lzma and
zstd are handled too, and if the header is unusable we fall back to scanning for magics.
"""
import bz2
import lzma
import shutil
import struct
import subprocess
import sys
import zlib

MAGICS = [
    ("xz", b"\xfd7zXZ\x00"),
    ("gzip", b"\x1f\x8b\x08"),
    ("zstd", b"\x28\xb5\x2f\xfd"),
    ("bzip2", b"BZh"),
    ("lzma", b"\x5d\x00\x00\x00"),
]


def decompress(kind, blob):
    if kind == "xz":
        return lzma.LZMADecompressor(format=lzma.FORMAT_XZ).decompress(blob)
    if kind == "lzma":
        return lzma.LZMADecompressor(format=lzma.FORMAT_ALONE).decompress(blob)
    if kind == "gzip":
        return zlib.decompressobj(wbits=31).decompress(blob)
    if kind == "bzip2":
        return bz2.BZ2Decompressor().decompress(blob)
    if kind == "zstd":  # no zstd in the stdlib: use the zstd tool
        if not shutil.which("zstd"):
            raise RuntimeError("kernel is zstd-compressed but the zstd tool is missing (apt-get install zstd)")
        p = subprocess.run(["zstd", "-dcq"], input=blob, capture_output=True)
        return p.stdout  # trailing data after the frame makes zstd complain; the output is complete
    raise RuntimeError(f"unknown compression {kind}")


def kind_of(blob):
    for kind, magic in MAGICS:
        if blob.startswith(magic):
            return kind
    return None


def is_elf(data):
    return len(data) > 64 and data[:4] == b"\x7fELF"


def from_header(img):
    if len(img) < 0x250 or img[0x202:0x206] != b"HdrS":
        return None
    version = struct.unpack_from("<H", img, 0x206)[0]
    if version < 0x208:
        return None
    setup_sects = img[0x1F1] or 4
    pm_start = (setup_sects + 1) * 512
    off, length = struct.unpack_from("<II", img, 0x248)
    blob = img[pm_start + off: pm_start + off + length]
    kind = kind_of(blob)
    return (kind, blob) if kind else None


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: extract-vmlinux.py VMLINUZ OUT_VMLINUX")
    img = open(sys.argv[1], "rb").read()
    candidates = []
    hdr = from_header(img)
    if hdr:
        candidates.append(hdr)
    for kind, magic in MAGICS:  # fallback: every occurrence of every magic
        pos = img.find(magic)
        while pos != -1:
            candidates.append((kind, img[pos:]))
            pos = img.find(magic, pos + 1)
    for kind, blob in candidates:
        try:
            data = decompress(kind, blob)
        except (lzma.LZMAError, zlib.error, OSError, EOFError, ValueError):
            continue
        if is_elf(data):
            with open(sys.argv[2], "wb") as f:
                f.write(data)
            print(f"extract-vmlinux: {kind} payload -> {len(data)} byte ELF {sys.argv[2]}")
            return
    sys.exit(f"extract-vmlinux: no compressed ELF kernel found in {sys.argv[1]}")


if __name__ == "__main__":
    main()
