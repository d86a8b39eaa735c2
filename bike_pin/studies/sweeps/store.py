"""The results of a sweep: a Parquet dataset of one file per finished point, compacted at the end.

Nothing finished is lost: as points complete the client writes each row as
its own small Parquet file, atomically, into the dataset directory
``DIR/points``; a completed sweep compacts them into one file.
"""
from __future__ import annotations

import os
import re
import sys
import uuid
from pathlib import Path

from .options import SweepError

#: Sub-directory of the output directory holding the Parquet dataset.
DATASET_DIR = "points"
#: The names of the files a store writes (one point, or a compacted part); any other ``*.parquet`` in
#: ``DIR/points`` is foreign: reported once and left alone, never merged nor deleted.
OWN_FILE = re.compile(r"^(pt-[0-9a-f]{8,64}|part-[0-9a-f]{12})\.parquet$")


class SweepStore:
    """The results of a sweep directory: ``DIR/points/*.parquet`` (a Parquet dataset)."""

    def __init__(self, out):
        self.root = Path(out)
        self.dir = self.root / DATASET_DIR
        self.reported: set[Path] = set()
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            why = exc.strerror or type(exc).__name__
            raise SweepError(f"{self.dir}: cannot create the sweep's directory ({why})") from None

    def check_writable(self) -> None:
        """A :class:`SweepError` unless files can be created and removed in ``DIR/points``.

        Tried for real (a probe file, removed at once), so that a read-only directory or file system is
        found before any point runs, whoever runs the sweep (the permission bits do not stop root).
        """
        probe = self.dir / f".tmp-{uuid.uuid4().hex}-probe"
        try:
            probe.touch(exist_ok=False)
            probe.unlink()
        except OSError as exc:
            why = exc.strerror or type(exc).__name__
            raise SweepError(f"{self.dir}: cannot write the sweep's results there ({why})") from None

    def files(self) -> list[Path]:
        """The store's own files (:data:`OWN_FILE`); foreign ones are reported on stderr, once per store."""
        own, foreign = [], []
        for p in sorted(self.dir.glob("*.parquet")):
            if p.name.startswith((".", "_")):
                continue
            (own if OWN_FILE.match(p.name) else foreign).append(p)
        new = [p for p in foreign if p not in self.reported]
        if new:
            self.reported.update(new)
            print(f"bike-pin: warning: {self.dir}: {len(new)} file(s) not written by a sweep left alone: "
                  f"{', '.join(p.name for p in new[:5])}{' ...' if len(new) > 5 else ''}", file=sys.stderr)
        return own

    def _read(self, f):
        """One of the store's files as an Arrow table, its ``key`` column checked.

        A file of another program or version is a :class:`SweepError` naming it.
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            t = pq.read_table(f)
        except FileNotFoundError:
            raise
        except (OSError, pa.ArrowException) as exc:
            raise SweepError(f"{f}: not a readable Parquet file of a sweep ({' '.join(str(exc).split())[:120]}); "
                             "move it away and rerun") from None
        if "key" not in t.column_names:
            raise SweepError(f"{f}: no column 'key': not a file of a sweep; move it away and rerun")
        typ = t.schema.field("key").type
        if not (pa.types.is_string(typ) or pa.types.is_large_string(typ)):
            raise SweepError(f"{f}: column 'key' is of type {typ}, expected string: not a file of a sweep; "
                             "move it away and rerun")
        return t

    def load(self):
        """All stored rows (pandas DataFrame), one per key (the newest file wins)."""
        import pandas as pd
        import pyarrow as pa

        tables = []
        for f in sorted(self.files(), key=lambda p: p.stat().st_mtime_ns):
            try:
                tables.append(self._read(f))
            except FileNotFoundError:  # compacted away by a concurrent sweep
                continue
        if not tables:
            return pd.DataFrame(columns=["key"])
        # one Arrow table, then one DataFrame (a DataFrame per file costs ten times as much); the files
        # of older versions or other settings may differ in columns and types: unified, missing ones null
        try:
            df = pa.concat_tables(tables, promote_options="permissive").to_pandas()
        except pa.ArrowException as exc:
            why = " ".join(str(exc).split())[:160]
            raise SweepError(f"{self.dir}: its files do not fit together ({why})") from None
        return df.drop_duplicates("key", keep="last").reset_index(drop=True)

    def _write(self, table, name: str) -> Path:
        import pyarrow.parquet as pq

        path = self.dir / name
        tmp = self.dir / f".tmp-{uuid.uuid4().hex}-{name}"
        try:
            pq.write_table(table, tmp)
            with open(tmp, "rb") as f:
                os.fsync(f.fileno())
            os.replace(tmp, path)
        finally:
            if tmp.exists():
                tmp.unlink()
        return path

    def add(self, row: dict) -> Path:
        """Persist one finished point (atomically: a crash leaves the file whole or absent)."""
        import pyarrow as pa

        # straight to Arrow: a one-row DataFrame costs 3-4 times as much, once per point in the client
        return self._write(pa.Table.from_pylist([row]), f"pt-{row['key']}.parquet")

    def compact(self) -> Path | None:
        """Merge every file into one, then remove the merged ones."""
        files = self.files()
        if len(files) <= 1:
            return files[0] if files else None
        import pyarrow as pa

        df = self.load()
        path = self._write(pa.Table.from_pandas(df, preserve_index=False), f"part-{uuid.uuid4().hex[:12]}.parquet")
        for f in files:
            if f != path:
                try:
                    f.unlink()
                except FileNotFoundError:
                    pass
        return path


def load_table(out):
    """The table stored in a sweep directory (pandas DataFrame)."""
    return SweepStore(out).load()


__all__ = ["DATASET_DIR", "SweepStore", "load_table"]
