# common.py - helpers shared by the subcommands: reading a program, -p overrides, JSON output
from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import CtlError, Diagnostic

__all__ = ["read_program", "parse_overrides", "print_json"]


def read_program(path: str) -> str:
    """The text of a program file, or a CtlError saying why it cannot be read."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CtlError(Diagnostic(f"no such file: {path}", file=path)) from None
    except UnicodeDecodeError as exc:
        raise CtlError(Diagnostic(f"not a UTF-8 text file ({exc.reason} at byte {exc.start})", file=path)) from None
    except OSError as exc:
        raise CtlError(Diagnostic(f"cannot read the file: {exc.strerror}", file=path)) from None


def parse_overrides(items: list[str] | None) -> dict[str, str]:
    """``-p name=value`` options as a dict of source texts (checked by the compiler)."""
    out: dict[str, str] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise CtlError(Diagnostic(f"bad -p option `{item}`", file="<command line>",
                                      hint="write -p name=value, e.g. -p speed=20mm/s or -p 'speed=20 mm/s'"))
        out[name.strip()] = value.strip()
    return out


def print_json(data) -> None:
    json.dump(data, sys.stdout, indent=2, ensure_ascii=False)
    sys.stdout.write("\n")
