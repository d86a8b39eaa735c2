"""The files and directories one command writes: checked first, removed together on failure.

Used by the CLI and by the commands' own modules (``demo``, ...); below both,
so neither imports the other for it.  Each file itself is written atomically
(:func:`bike_pin.simulate.atomic_write`).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import List, Optional



class Outputs:
    """The outputs of one command: checked before the work, removed together if one fails.

    ``check(path, flag)`` (a file) or ``directory(path, flag)`` (a directory
    that may be created) before computing; afterwards, inside ``with
    outputs:``, ``make_directory(path)`` and ``write(path, fn)``.  On an
    exception inside the ``with`` block every file written so far by this
    command is removed, and every directory it created that is left empty.
    """

    def __init__(self):
        self.planned: List[str] = []
        self.written: List[str] = []
        self.created: List[Path] = []

    def check(self, path, flag: str) -> Optional[str]:
        """Check that the file ``path`` can be written (its directory must exist); ``None`` passes."""
        if path is None:
            return None
        from .simulate import OutputPathError, check_output_path

        p = check_output_path(path, flag)
        ap = os.path.realpath(p)
        if ap in [os.path.realpath(q) for q in self.planned]:
            raise OutputPathError(f"{flag} {p}: the same file is given for two outputs")
        self.planned.append(p)
        return p

    def directory(self, path, flag: str) -> Path:
        """Check that ``path`` is a directory or can be created (its nearest existing ancestor writable)."""
        from .simulate import OutputPathError

        if not os.fspath(path):
            raise OutputPathError(f"{flag}: empty directory name")
        p = Path(os.fspath(path))
        if p.exists() and not p.is_dir():
            raise OutputPathError(f"{flag} {p}: exists and is not a directory")
        parent = p.absolute()
        while not parent.exists():
            parent = parent.parent
        if not parent.is_dir():
            raise OutputPathError(f"{flag} {p}: {parent} is not a directory")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise OutputPathError(f"{flag} {p}: directory {parent} is not writable")
        return p

    def make_directory(self, path) -> Path:
        """Create ``path`` (and missing parents), remembered for removal on failure."""
        p = Path(os.fspath(path))
        missing = []
        a = p.absolute()
        while not a.exists():
            missing.append(a)
            a = a.parent
        p.mkdir(parents=True, exist_ok=True)
        self.created.extend(reversed(missing))  # outermost first
        return p

    def write(self, path, fn) -> None:
        """``fn(path)`` writes the file; it is removed again if a later output fails."""
        fn(path)
        self.written.append(os.fspath(path))

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            for p in self.written:
                try:
                    os.unlink(p)
                except OSError:
                    pass
            for d in reversed(self.created):  # innermost first; only if left empty
                try:
                    d.rmdir()
                except OSError:
                    pass
        return False
