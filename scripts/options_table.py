#!/usr/bin/env python3
"""Prints the README's table of every option of every mimesh subcommand, from the binary's own
--help (so the table cannot drift from the code): scripts/options_table.py build/tools/mimesh/mimesh"""
import re
import subprocess
import sys

binary = sys.argv[1]
print("| subcommand | option | value | what, default and unit |")
print("|---|---|---|---|")
for cmd in ["resample", "batch", "boolean", "csg", "check", "compare"]:
    text = subprocess.run([binary, cmd, "--help"], capture_output=True, text=True).stdout
    options = text.split("Options:", 1)[1].split("\n\n", 1)[0] if "Options:" in text else ""
    rows, current = [], None
    for line in options.splitlines():
        m = re.match(r"^  (-\S+(?:,--\S+)?)\s*(.*)$", line)
        if m:
            flag, rest = m.groups()
            parts = re.split(r"\s{2,}", rest, maxsplit=1)
            value = parts[0] if parts else ""
            desc = parts[1] if len(parts) > 1 else ""
            if value and not re.match(r"^(TEXT|FLOAT|INT|UINT)", value):
                desc, value = (value + " " + desc).strip(), ""
            current = [flag, value, desc]
            rows.append(current)
        elif current is not None and line.strip():
            current[2] = (current[2] + " " + line.strip()).strip()
    for flag, value, desc in rows:
        if flag == "-h,--help":
            continue
        value = value.replace("|", "\\|")
        desc = desc.replace("|", "\\|")
        print(f"| {cmd} | `{flag}` | {value} | {desc} |")
