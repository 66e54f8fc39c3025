#!/usr/bin/env python3
"""Rewrites Xsens text exports (as `imucal simulate` writes them) in another export
layout, for bench/layouts.sh: the same samples, printed the same way, under another
header, delimiter, column set and line ending.

Usage: layouts.py LAYOUT IN_DIR OUT_DIR. LAYOUT is NAME-DELIMITER-COLUMNS[-crlf]:
  NAME     long (the 12-line MT Manager header), short (Start Time, Update Rate) or
           mtw2 (MT Manager 2022.2's MTw2 header: trailing blanks, Option Flags);
  DELIM    tab, space, comma or semicolon;
  COLUMNS  9 (PacketCounter, SampleTimeFine, Acc, Gyr), 19 (PacketCounter,
           SampleTimeFine, the UTC date and free acceleration left empty, or NaN for
           mtw2, Acc, Gyr, Mag) or 25 (19 and the orientation quaternion and Euler
           angles).
"""
import os
import sys

DELIMITERS = {"tab": "\t", "space": " ", "comma": ",", "semicolon": ";"}
CHANNELS = ["Acc_X", "Acc_Y", "Acc_Z", "Gyr_X", "Gyr_Y", "Gyr_Z"]


def header(name, device, eol):
    if name == "long":
        lines = ["// General information:", "//  MT Manager version: 2022.0.0",
                 "//  XDA version: 2022.0.0 build 7085 rev 119802", "// Device information:",
                 f"//  DeviceId: {device}", "//  ProductCode: MTi-630-8A1G6",
                 "//  Firmware revision: 1.12.0", "// Device settings:", "//  Update Rate: 100.0Hz",
                 "//  Filter Profile: General(11.0)", "//  Option Flags: AHS Disabled, ICC Disabled",
                 "// Device settings end"]
    elif name == "short":
        lines = ["// Start Time: Unknown", "// Update Rate: 100.0Hz"]
    else:
        lines = ["// Start Time: Unknown  ", "// Update Rate: 100.0Hz  ", "// Filter Profile: human (46.1)  ",
                 "// Option Flags: AHS Disabled, ICC Disabled  ", "// Firmware Version: 4.0.2  "]
    return "".join(line + eol for line in lines)


def convert(layout, src, dst):
    parts = layout.split("-")
    name, delimiter, columns = parts[0], DELIMITERS[parts[1]], int(parts[2])
    eol = "\r\n" if parts[-1] == "crlf" else "\n"
    with open(src) as f:
        lines = f.read().splitlines()
    device = next((l.split(":", 1)[1].strip() for l in lines if "DeviceId:" in l), "SIM00001")
    at = next(i for i, l in enumerate(lines) if not l.startswith("//"))
    names = lines[at].split("\t")
    index = {n: i for i, n in enumerate(names)}
    missing = "NaN" if name == "mtw2" else ""
    empty = ["UTC_Nano", "UTC_Year", "UTC_Month", "UTC_Day", "UTC_Hour", "FreeAcc_X", "FreeAcc_Y", "FreeAcc_Z"]
    extra = ["Quat_q0", "Quat_q1", "Quat_q2", "Quat_q3", "Roll", "Pitch"]
    out_names = ["PacketCounter", "SampleTimeFine"] + (empty if columns >= 19 else []) + CHANNELS
    if columns >= 19:
        out_names += ["Mag_X", "Mag_Y", "Mag_Z"]
    if columns >= 25:
        out_names += extra
    with open(dst, "w", newline="") as out:
        out.write(header(name, device, eol))
        out.write(delimiter.join(out_names) + eol)
        for line in lines[at + 1:]:
            f = line.split("\t")
            row = []
            for n in out_names:
                if n in empty:
                    # Space-delimited files cannot hold an empty field: NaN instead.
                    row.append(missing if missing or delimiter != " " else "NaN")
                elif n in index:
                    row.append("NaN" if name == "mtw2" and n == "SampleTimeFine" else f[index[n]])
                else:
                    row.append("0.5")
            out.write(delimiter.join(row) + eol)


def main():
    layout, src_dir, dst_dir = sys.argv[1:4]
    os.makedirs(dst_dir, exist_ok=True)
    for entry in sorted(os.listdir(src_dir)):
        if entry.endswith(".txt"):
            convert(layout, os.path.join(src_dir, entry), os.path.join(dst_dir, entry))


if __name__ == "__main__":
    main()
