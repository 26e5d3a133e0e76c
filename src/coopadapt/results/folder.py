"""A run's results folder: every file in it comes from one run, or the folder is left alone.

The rules (what :func:`coopadapt.simulate` and ``coopadapt run`` do):

- A folder that does not exist, or is empty, is created and written in place, so a run
  that is killed leaves its ``scenario.toml`` and a readable partial ``trajectory.h5``
  there, and nothing else.
- A folder that holds files is refused (:class:`ResultsFolderError`, exit code 2) unless
  ``force`` is given; then the run is written into a fresh hidden sibling
  (``.<name>.new-<random>``) that replaces the old folder as a whole when the run ends
  (finished, diverged or interrupted). A run that is killed meanwhile leaves the old folder
  as it was (its partial data stay in the sibling).
- A run that cannot be written (a full disk, an I/O error) stops; what it wrote is removed
  and the error is one line; an earlier run in the folder is untouched.
- Nothing is created before the scenario was validated and built, and a path that cannot
  hold a folder (under a regular file, on a read-only file system, without permission) is
  refused before anything runs.

Other writers of results files (``animation.gif``, viewer assets) go through the same
object: :meth:`ResultsFolder.write` while the run's folder is open, or
:func:`write_atomic` to add a file to a finished folder; either way a file appears whole
(written under a temporary name, then renamed) or not at all.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from coopadapt.errors import CoopAdaptError
from coopadapt.interrupts import shielded

__all__ = ["ResultsFolder", "ResultsFolderError", "check_location", "write_atomic"]


class ResultsFolderError(CoopAdaptError):
    """A results folder that cannot be used or written: where, why, and what to do."""

    def __init__(self, path: str | Path, problem: str, fix: str = "choose another --out"):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"results folder {self.path!r}: {problem}; {fix}")

    @classmethod
    def from_os_error(cls, path: str | Path, err: OSError) -> ResultsFolderError:
        """The error for a failed write: the system's reason, and that nothing was kept."""
        return cls(
            path,
            f"cannot write there ({_reason(err)}); nothing of this run was kept and an earlier run "
            "in that folder is untouched",
            "free some space or choose another --out",
        )


def _reason(err: OSError) -> str:
    """The system's one-line reason for a failed write (HDF5's messages span lines)."""
    code = err.errno
    if code is None:  # h5py's errors carry it in their text
        found = re.search(r"errno = (\d+)", str(err))
        code = int(found.group(1)) if found else None
    if code is not None:
        return os.strerror(code)
    return " ".join(str(err).split())[:200]


def check_location(path: str | Path) -> None:
    """Refuse a path that cannot become a folder we can write, without creating anything."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ResultsFolderError(path, "it is a file, not a folder")
    ancestor = path
    while not ancestor.exists():
        if ancestor.parent == ancestor:
            break
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ResultsFolderError(path, f"{str(ancestor)!r} is a file, not a folder")
    try:
        read_only = bool(os.statvfs(ancestor).f_flag & os.ST_RDONLY)
    except OSError:
        read_only = False
    if read_only:
        raise ResultsFolderError(path, f"{str(ancestor)!r} is on a read-only file system")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ResultsFolderError(path, f"no permission to write in {str(ancestor)!r}")


def write_atomic(path: str | Path, content: str | bytes | Callable[[Path], None]) -> Path:
    """Write a file whole or not at all: under a temporary name, then renamed into place.

    ``content`` is text, bytes, or a function that writes the file at the path it is given
    (the temporary path keeps the file's suffix, so writers that read it, like matplotlib's
    ``savefig``, choose the right format).
    """
    path = Path(path)
    tmp = path.with_name(f".partial-{path.name}")
    try:
        if callable(content):
            content(tmp)
        elif isinstance(content, bytes):
            tmp.write_bytes(content)
        else:
            tmp.write_text(content)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


class ResultsFolder:
    """Where one run writes its files (see the module docstring for the rules).

    Checks happen here, before anything exists; :meth:`writing` creates the folder (or the
    fresh sibling), and on leaving commits it (also after a ``KeyboardInterrupt``: the
    partial run is kept) or removes it (any other exception).
    """

    def __init__(self, path: str | Path, *, force: bool = False):
        self.path = Path(path)
        self.force = force
        check_location(self.path)
        held = sorted(p.name for p in self.path.iterdir()) if self.path.is_dir() else []
        if held and not force:
            shown = ", ".join(held[:4]) + (", ..." if len(held) > 4 else "")
            raise ResultsFolderError(
                self.path,
                f"it already holds files ({shown})",
                "give --force to replace it as a whole, or choose another --out",
            )
        self._replace = bool(held)
        self._created = False
        self.work: Path | None = None  # the folder being written

    def open(self) -> Path:
        """Create the folder being written (the folder itself, or a fresh sibling)."""
        try:
            if self._replace:
                self.work = Path(
                    tempfile.mkdtemp(prefix=f".{self.path.name}.new-", dir=self.path.parent)
                )
            else:
                self._created = not self.path.is_dir()
                self.path.mkdir(parents=True, exist_ok=True)
                self.work = self.path
        except OSError as err:
            raise ResultsFolderError.from_os_error(self.path, err) from err
        return self.work

    def file(self, name: str) -> Path:
        """The path of ``name`` in the folder being written."""
        if self.work is None:
            raise RuntimeError("the results folder is not open")
        return self.work / name

    def write(self, name: str, content: str | bytes | Callable[[Path], None]) -> Path:
        """Write ``name`` whole or not at all (see :func:`write_atomic`)."""
        try:
            return write_atomic(self.file(name), content)
        except OSError as err:
            raise ResultsFolderError.from_os_error(self.path, err) from err

    def commit(self) -> None:
        """Put the written folder in place (replacing the old one when forced)."""
        if self.work is None or not self._replace:
            return
        with shielded():
            trash = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.old-", dir=self.path.parent))
            os.replace(self.path, trash / self.path.name)
            os.replace(self.work, self.path)
            self.work = self.path
            shutil.rmtree(trash, ignore_errors=True)

    def discard(self) -> None:
        """Remove what this run wrote (an earlier run's folder is never touched)."""
        if self.work is None:
            return
        with shielded():
            if self._replace or self._created:
                shutil.rmtree(self.work, ignore_errors=True)
            else:  # the folder existed, empty: empty it again
                for child in self.work.iterdir():
                    if child.is_dir():
                        shutil.rmtree(child, ignore_errors=True)
                    else:
                        child.unlink(missing_ok=True)
            self.work = None

    @contextmanager
    def writing(self) -> Iterator[ResultsFolder]:
        """Open the folder; commit it on leaving (or after Ctrl-C), remove it on an error."""
        self.open()
        try:
            yield self
        except KeyboardInterrupt:
            self.commit()
            raise
        except BaseException:
            self.discard()
            raise
        self.commit()
