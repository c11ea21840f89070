# common.py - helpers shared by the subcommands: reading a program, output files, -p overrides, JSON
"""What every subcommand needs at its edges, in one place so that each rule is kept once:

* :func:`read_program` / :func:`read_stdin` — a program's text: only a regular file (not a
  folder, a device such as ``/dev/zero``, or a FIFO), at most :data:`MAX_PROGRAM_BYTES`, UTF-8
  with an optional byte-order mark; a bad byte is reported at its line and column;
* :func:`output_path` — a file the command will write (trace, plot, saved session), checked
  before any work starts: a folder, a missing folder or an unwritable place is a usage error
  (exit 2), never an internal error halfway through a run;
* :func:`print_json` — strict JSON only (RFC 8259): a NaN or an infinity becomes ``null``, so
  every JSON parser accepts the output;
* :func:`parse_overrides` — ``-p name=value`` options;
* :func:`seed_value`, :func:`seconds_value` — argparse types for ``--seed`` (0 to 2**32 - 1)
  and ``--max-time`` (positive seconds, ``inf`` for none; NaN is refused), one rule for every
  command that takes them.
"""

from __future__ import annotations

import json
import math
import os
import stat
import sys

from ..errors import CtlError, Diagnostic

__all__ = ["read_program", "read_stdin", "open_regular", "replace_file", "output_folder", "decode_program", "output_path", "parse_overrides",
           "print_json", "strict_json", "seed_value", "seconds_value", "MAX_PROGRAM_BYTES"]

#: The largest program read (bytes): far above any real program (a 100,000-line one is about
#: 4 MB), far below what would exhaust memory.
MAX_PROGRAM_BYTES = 64 * 1024 * 1024

_BOM = "\ufeff"


def read_program(path: str) -> str:
    """The text of a program file, or a CtlError saying why it cannot be read."""
    try:
        with open_regular(path) as f:
            mode = os.fstat(f.fileno()).st_mode
            if stat.S_ISDIR(mode):
                raise CtlError(Diagnostic("is a folder, not a program file", file=path))
            if not stat.S_ISREG(mode):
                raise CtlError(Diagnostic("not a regular file (a device, pipe or socket); "
                                          "a program is read from a file or from standard input (-)",
                                          file=path))
            data = f.read(MAX_PROGRAM_BYTES + 1)
    except FileNotFoundError:
        raise CtlError(Diagnostic(f"no such file: {path}", file=path)) from None
    except IsADirectoryError:
        raise CtlError(Diagnostic("is a folder, not a program file", file=path)) from None
    except OSError as exc:
        raise CtlError(Diagnostic(f"cannot read the file: {exc.strerror or exc}", file=path)) from None
    return decode_program(data, path)


def open_regular(path: str):
    """``path`` opened for reading in binary, without blocking: opening a FIFO waits for a
    writer, so it is opened with ``O_NONBLOCK`` (the caller's ``fstat`` then refuses it) and
    set back to blocking for a file that is read."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_stdin(stream=None) -> str:
    """A program from standard input, with the same limits and decoding as a file."""
    stream = stream if stream is not None else sys.stdin
    buffer = getattr(stream, "buffer", None)
    if buffer is None:  # a text stream (tests): already decoded
        text = stream.read(MAX_PROGRAM_BYTES + 1)
        return decode_program(text.encode("utf-8", "surrogatepass"), "<stdin>")
    return decode_program(buffer.read(MAX_PROGRAM_BYTES + 1), "<stdin>")


def decode_program(data: bytes, path: str) -> str:
    """``data`` as program text: size-checked, UTF-8, a leading byte-order mark dropped."""
    if len(data) > MAX_PROGRAM_BYTES:
        raise CtlError(Diagnostic(f"the program is larger than {MAX_PROGRAM_BYTES // (1024 * 1024)} MB",
                                  file=path, hint="is this the right file?"))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise CtlError(Diagnostic(f"not UTF-8 text: byte 0x{data[exc.start]:02x} cannot start "
                                  f"or continue a character", line, col, path,
                                  hint="save the file as UTF-8")) from None
    return text[1:] if text.startswith(_BOM) else text


def output_path(path: str, what: str = "output") -> str:
    """``path`` made absolute, once it is known that the command can write a file there.

    A folder, a path in a folder that does not exist, or a place the user cannot write is a
    :class:`CtlError` (exit 2) naming ``what`` ("trace", "plot"). An existing non-regular file
    (``/dev/null``, ``/dev/stdout``) is accepted; a write that fails later (a full disk) is the
    writer's to report. Nothing is created here.
    """
    full = os.path.abspath(os.path.expanduser(path))
    where = f"--{what}" if what in ("trace", "plot") else what
    if os.path.isdir(full) or path.endswith(os.sep):
        raise CtlError(Diagnostic(f"{where} {path}: is a folder; give a file name",
                                  file="<command line>", hint=f"e.g. {os.path.join(path, 'out.csv')}"))
    folder = os.path.dirname(full)
    if not os.path.isdir(folder):
        raise CtlError(Diagnostic(f"{where} {path}: the folder {folder} does not exist",
                                  file="<command line>", hint="create it first, or write elsewhere"))
    if os.path.exists(full):
        if not os.access(full, os.W_OK):
            raise CtlError(Diagnostic(f"{where} {path}: the file cannot be written (permission denied)",
                                      file="<command line>"))
    elif not os.access(folder, os.W_OK | os.X_OK):
        raise CtlError(Diagnostic(f"{where} {path}: the folder {folder} cannot be written "
                                  "(permission denied)", file="<command line>"))
    return full


def output_folder(path: str, option: str, names: tuple[str, ...] = ()) -> str:
    """``path`` as the folder a command writes its files ``names`` into, made when missing,
    checked before any work starts: a file, a folder that cannot be made, or one of ``names``
    that is a folder there is a :class:`CtlError` (exit 2) naming ``option`` (``--out``)."""
    where = f"{option} {path}"
    if os.path.exists(path) and not os.path.isdir(path):
        raise CtlError(Diagnostic(f"{where}: is a file, not a folder", file="<command line>",
                                  hint=f"{option} names the folder the files are written to"))
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise CtlError(Diagnostic(f"{where}: cannot make the folder: {exc.strerror or exc}",
                                  file="<command line>")) from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise CtlError(Diagnostic(f"{where}: the folder cannot be written (permission denied)",
                                  file="<command line>"))
    for name in names:
        if os.path.isdir(os.path.join(path, name)):
            raise CtlError(Diagnostic(f"{where}: {name} there is a folder", file="<command line>",
                                      hint=f"remove it, or give another {option}"))
    return path


def replace_file(path: str, text: str) -> None:
    """Write ``text`` over the file ``path`` whole or not at all: into a new file beside it, then
    renamed over it (a signal or a full disk halfway leaves the old file as it was). The file
    keeps its permissions; a symbolic link keeps pointing at the file it names. A file that
    cannot be written is a :class:`CtlError` (exit 2)."""
    import tempfile

    target = os.path.realpath(path)
    try:
        info = os.stat(target)
        if not os.access(target, os.W_OK) or not info.st_mode & 0o222:
            raise PermissionError(13, "Permission denied")
        try:
            fd, temporary = tempfile.mkstemp(prefix=f".{os.path.basename(target)}.", suffix=".tmp",
                                             dir=os.path.dirname(target))
        except PermissionError:  # a folder we may not add to, around a file we may write: in place
            with open(target, "w", encoding="utf-8", newline="") as out:
                out.write(text)
            return
        try:
            with os.fdopen(fd, "w", encoding="utf-8", newline="") as out:
                out.write(text)
                out.flush()
                os.fsync(out.fileno())
            os.chmod(temporary, stat.S_IMODE(info.st_mode))
            os.replace(temporary, target)
        except BaseException:
            try:
                os.unlink(temporary)
            except OSError:
                pass
            raise
    except OSError as exc:
        raise CtlError(Diagnostic(f"cannot write the file: {exc.strerror or exc}", file=path)) from None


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


def seed_value(text: str) -> int:
    """``--seed``: a whole number from 0 to 2**32 - 1 (what the noise generator takes)."""
    import argparse
    try:
        value = int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 0 <= value < 2 ** 32:
        raise argparse.ArgumentTypeError(f"must be between 0 and {2 ** 32 - 1}, got {value}")
    return value


def seconds_value(text: str) -> float:
    """``--max-time``: a positive number of seconds, or ``inf`` for no limit."""
    import argparse
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text!r}") from None
    if math.isnan(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds (or inf for no limit), got {text}")
    return value


def strict_json(data):
    """``data`` with every non-finite float replaced by None (JSON has no NaN or Infinity)."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: strict_json(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [strict_json(v) for v in data]
    return data


def print_json(data) -> None:
    """Print ``data`` as strict JSON (indented, UTF-8)."""
    json.dump(strict_json(data), sys.stdout, indent=2, ensure_ascii=False, allow_nan=False)
    sys.stdout.write("\n")
