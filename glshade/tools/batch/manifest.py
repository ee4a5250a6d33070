"""The batch manifest: one JSON line per job run, appended as records arrive.

The last line for an output is its state. Lines are written whole (one ``write`` of the
line, then a flush), so a run that is interrupted — even with SIGKILL — leaves at most a
final line cut short; :func:`last_status` skips such a line, and the next run starts on a
new line. Every failure to open or write the file is a :class:`~glshade.errors.GlshadeError`
naming it (a directory, a read-only folder, a full disk): without its manifest a batch
cannot say what it did, so the run stops.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

from glshade.errors import GlshadeError
from glshade.files import read_regular_file


def last_status(path: str | os.PathLike) -> dict[str, str]:
    """Output path -> the ``status`` of its last line in the manifest at ``path``.

    A missing manifest gives ``{}``; lines that are not JSON objects (a line cut short by
    a crash) are skipped.

    Raises
    ------
    GlshadeError
        The manifest exists but cannot be read.
    """
    return {k: str(rec.get("status")) for k, rec in last_records(path).items()}


def last_records(path: str | os.PathLike) -> dict[str, dict]:
    """Output path -> its last record in the manifest at ``path`` (as :func:`last_status`)."""
    _not_a_folder(Path(path))
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return {}  # /dev/null, /dev/full, a FIFO: nothing to resume from (and no end)
        data = read_regular_file(path, "manifest", GlshadeError)
    except FileNotFoundError:
        return {}
    except OSError as e:
        raise GlshadeError(f"--manifest {path}: cannot read it ({e.strerror or e})") from None
    out: dict[str, dict] = {}
    for line in data.splitlines():
        try:
            rec = json.loads(line)
        except ValueError:
            continue
        if isinstance(rec, dict) and isinstance(rec.get("output"), str):
            out[rec["output"]] = rec
    return out


def _not_a_folder(path: Path) -> None:
    if path.is_dir():
        raise GlshadeError(
            f"--manifest {path}: is a directory; give a file name, e.g. {path / 'manifest.jsonl'}"
        )


class Manifest:
    """An open manifest: ``Manifest(path, append=True)``, then :meth:`write` per record."""

    def __init__(self, path: str | os.PathLike, append: bool = True) -> None:
        self.path = Path(path)
        self.failed = False  # a write failed: nothing more is written
        _not_a_folder(self.path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._f = open(self.path, "ab" if append else "wb")  # noqa: SIM115
            if append and self.path.is_file() and self._f.tell() > 0:
                self._end_cut_line()
        except OSError as e:
            raise GlshadeError(
                f"cannot write the manifest {self.path}: {e.strerror or e}"
            ) from None

    def _end_cut_line(self) -> None:
        """Start on a new line if the previous run's last line was cut short."""
        with open(self.path, "rb") as f:
            f.seek(-1, os.SEEK_END)
            if f.read(1) != b"\n":
                self._f.write(b"\n")
                self._f.flush()

    def write(self, rec: dict) -> None:
        """Append one record as one JSON line and flush it to the OS."""
        line = (json.dumps(rec, default=str) + "\n").encode("utf-8")
        if self.failed:
            raise GlshadeError(f"cannot write the manifest {self.path}: an earlier write failed")
        try:
            self._f.write(line)
            self._f.flush()
        except OSError as e:
            self.failed = True
            raise GlshadeError(
                f"cannot write the manifest {self.path}: {e.strerror or e}"
            ) from None

    def close(self) -> None:
        try:
            self._f.close()
        except OSError:  # the data of a failed flush: already reported by write
            pass

    def __enter__(self) -> Manifest:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
