"""Results of a study on disk: one Parquet file per finished chunk, then one table.

Rows reach the disk as chunks finish (written whole to a temporary name, then renamed,
so a file is either complete or absent). Each chunk's name carries its row count and a
hash of its bytes, so a chunk damaged later (a truncated copy, a flipped bit) is known as
such, named, moved to ``chunks/damaged/`` and its runs recomputed, never read as rows.
Re-running a study reads the run keys already there and skips them: an interrupted study
resumes. :meth:`ResultStore.consolidate` writes ``results.parquet`` and ``results.csv``
with exactly one row per run of the study, in the study's order, whatever order the
chunks finished in.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any, Callable, Sequence

import pandas as pd

from ..analysis.metrics import METRIC_INFO
from ..stress.corners import SUMMARY_COLUMNS
from suspension_common.params import ParameterError
from .design import Study
from .runs import STATUS_OK
from .vehicle import VEHICLE_RESULT_COLUMNS, VehicleStudy

#: Factor columns every study has, in table order; ``ctrl.*`` and ``scale.*`` follow.
FACTOR_COLUMNS = ("run_key", "run_index", "controller", "strategy", "controller_preset", "current_a", "family",
                  "family_value", "passive", "plant", "plant_preset", "road", "road_group", "road_type", "road_class",
                  "bump", "speed_kph", "road_seed", "duration_s_planned")
RESULT_COLUMNS = (*METRIC_INFO, "zeta_eq", "stress_component", *SUMMARY_COLUMNS, "status", "error")
#: Suffix of the file beside results.parquet holding the hash of its bytes.
HASH_SUFFIX = ".hash"
#: Where damaged chunk files are moved (inside ``chunks/``), out of the way of every reader.
DAMAGED_DIR = "damaged"
#: Read errors of a damaged Parquet file (pyarrow's ArrowInvalid is a ValueError, a short read an OSError).
_READ_ERRORS = (OSError, ValueError, KeyError, IndexError, TypeError)


def column_order(columns: Sequence[str], results: Sequence[str] = RESULT_COLUMNS) -> list[str]:
    """Table column order: :data:`FACTOR_COLUMNS`, the ``ctrl.*``/``scale.*`` columns of ``columns`` sorted, results.

    Parameters
    ----------
    columns : sequence of str
        Columns of the table (only the varied-factor ones are taken from it).
    results : sequence of str, optional
        The result columns (a vehicle study's: :data:`.vehicle.VEHICLE_RESULT_COLUMNS`).

    Returns
    -------
    list of str
        Every column of a results table, in order.
    """
    varied = sorted(c for c in columns if c.startswith(("ctrl.", "scale.")))
    return [*FACTOR_COLUMNS, *varied, *results]


class ResultStore:
    """A study's output folder: chunk files as runs finish, then the consolidated table.

    Creating it creates ``out_dir/chunks`` and removes any ``*.tmp`` left by an interrupted write.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder.
    log : callable, optional
        Called with the line naming each damaged chunk.

    Raises
    ------
    ParameterError
        If the folder cannot be created.
    """

    def __init__(self, out_dir: str | Path, log: Callable[[str], Any] = print):
        self.dir = Path(out_dir)
        self.chunks_dir = self.dir / "chunks"
        self.log = log
        try:
            self.chunks_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ParameterError(f"--out {self.dir}: cannot create the folder ({exc.strerror})") from None
        for stale in self.chunks_dir.glob("*.tmp"):    # a write cut short by an interruption
            stale.unlink()

    def _chunk_files(self) -> list[Path]:
        return sorted(self.chunks_dir.glob("*.parquet"))

    def read_chunks(self, columns: Sequence[str] | None = None) -> list[pd.DataFrame]:
        """Every intact chunk's rows; each damaged one is named in one log line and moved to ``chunks/damaged/``.

        A chunk is intact when its bytes hash to the digest in its name and it holds the row count
        in its name, each with a run key.

        Parameters
        ----------
        columns : sequence of str, optional
            Columns to keep (all: None).

        Returns
        -------
        list of pandas.DataFrame
            One frame per intact chunk.
        """
        frames = []
        for path in self._chunk_files():
            try:
                frame = _read_chunk(path)
            except _ChunkDamaged as exc:
                self._set_aside(path, str(exc))
                continue
            frames.append(frame if columns is None else frame[list(columns)])
        return frames

    def _set_aside(self, path: Path, why: str) -> None:
        damaged = self.chunks_dir / DAMAGED_DIR
        damaged.mkdir(exist_ok=True)
        target = damaged / path.name
        n = 1
        while target.exists():       # the same chunk damaged again after a recompute
            target, n = damaged / f"{path.stem}.{n}{path.suffix}", n + 1
        os.replace(path, target)
        self.log(f"[study] damaged chunk {path} ({why}): moved to {target}; its runs are recomputed")

    def finished_keys(self) -> set[str]:
        """Run keys of every row in an intact chunk (the runs a resumed study skips); damaged chunks are set aside."""
        keys: set[str] = set()
        for frame in self.read_chunks(["run_key"]):
            keys.update(frame["run_key"])
        return keys

    def write_chunk(self, rows: Sequence[dict[str, Any]]) -> Path:
        """Write one finished chunk's rows atomically (temporary name, then rename).

        Parameters
        ----------
        rows : sequence of dict
            Result rows (:func:`.runs.run_chunk`), at least one.

        Returns
        -------
        pathlib.Path
            The chunk's Parquet file, ``chunks/<first run key>-<rows>-<hash of its bytes>.parquet``.
        """
        frame = pd.DataFrame(rows)
        tmp = self.chunks_dir / f"{rows[0]['run_key']}-{len(rows)}.tmp"
        frame.to_parquet(tmp, index=False)
        path = tmp.with_name(f"{tmp.stem}-{_digest(tmp.read_bytes())}.parquet")
        os.replace(tmp, path)
        return path

    def consolidate(self, study: Study) -> pd.DataFrame:
        """The study's rows (each run once, study order) -> results.parquet and .csv.

        Parameters
        ----------
        study : Study
            The study whose runs the table must hold (rows of other runs in the folder are left out).

        Returns
        -------
        pandas.DataFrame
            The table as read back from ``results.parquet``, columns in :func:`column_order`.

        Raises
        ------
        ParameterError
            If a run of ``study`` has no row yet.
        """
        index = {run.key: run.index for run in study.runs}
        frames = self.read_chunks()
        table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["run_key"])
        table = table[table["run_key"].isin(index)].drop_duplicates("run_key")
        if "status" not in table.columns:      # chunks from before failed rows: every row gave its numbers
            table["status"], table["error"] = STATUS_OK, ""
        missing = len(index) - len(table)
        if missing:
            raise ParameterError(f"{self.dir}: {missing} of {len(index)} runs have no result yet; "
                                 "run the study again to finish it")
        table["run_index"] = table["run_key"].map(index)
        table = table.sort_values("run_index").reset_index(drop=True)
        results = VEHICLE_RESULT_COLUMNS if isinstance(study, VehicleStudy) else RESULT_COLUMNS
        table = table.reindex(columns=column_order(table.columns, results))
        write_table(table, self.dir / "results")
        return load_results(self.dir)     # as every later reader sees it (Parquet's column types)


def write_table(table: pd.DataFrame, stem: Path) -> None:
    """``stem``.parquet (with the hash of its bytes in ``stem``.parquet.hash) and ``stem``.csv (floats with 17 digits).

    Each file is written to a temporary name and renamed, so it is either complete or absent.

    Parameters
    ----------
    table : pandas.DataFrame
        The table.
    stem : pathlib.Path
        Path without suffix.
    """
    for suffix, write in ((".parquet", lambda p: table.to_parquet(p, index=False)),
                          (".csv", lambda p: table.to_csv(p, index=False, float_format="%.17g"))):
        path = stem.with_suffix(suffix)
        tmp = path.with_name(path.name + ".tmp")
        write(tmp)
        if suffix == ".parquet":
            _replace_text(path.with_name(path.name + HASH_SUFFIX), _digest(tmp.read_bytes()))
        os.replace(tmp, path)


def _replace_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def load_results(out_dir: str | Path) -> pd.DataFrame:
    """The results table of a finished study folder as a DataFrame.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The study's ``--out`` folder.

    Returns
    -------
    pandas.DataFrame
        One row per run, study order; columns in :func:`column_order` (metrics in the units of
        :data:`.metrics.METRIC_INFO`).

    Raises
    ------
    ParameterError
        If the folder has no ``results.parquet``, or it is damaged (its bytes do not match the hash
        :func:`write_table` wrote beside it, or it is unreadable).
    """
    path = Path(out_dir) / "results.parquet"
    if not path.is_file():
        raise ParameterError(f"{out_dir}: no results.parquet; run suspension_study with --out {out_dir} first")
    try:
        digest = path.with_name(path.name + HASH_SUFFIX)
        if digest.is_file() and digest.read_text().strip() != _digest(path.read_bytes()):    # no hash: older
            raise ValueError(f"its bytes do not match {digest.name}")
        return pd.read_parquet(path)
    except _READ_ERRORS as exc:
        raise ParameterError(f"{path} is damaged ({_one_line(exc)}); run suspension_study again with --out "
                             f"{out_dir} to rebuild it from the chunks") from None


class _ChunkDamaged(Exception):
    """A chunk file that is not what its writer wrote (the message says how)."""


def _digest(data: bytes) -> str:
    return hashlib.blake2b(data, digest_size=8).hexdigest()


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:200] or type(exc).__name__


def _read_chunk(path: Path) -> pd.DataFrame:
    """A chunk's rows, checked against the row count and byte hash in its name (:meth:`ResultStore.write_chunk`).

    Raises
    ------
    _ChunkDamaged
        If the name is not a chunk's, the bytes do not hash to its digest, the file is unreadable, or it
        holds another number of rows or no run key.
    """
    parts = path.stem.split("-")
    if len(parts) not in (2, 3) or not parts[1].isdigit():
        raise _ChunkDamaged("not a chunk name <first run key>-<rows>-<hash>")
    try:
        data = path.read_bytes()
        if len(parts) == 3 and _digest(data) != parts[2]:    # a chunk from before the hash: row count only
            raise _ChunkDamaged(f"its {len(data)} bytes do not match the hash in its name")
        frame = pd.read_parquet(path)
        rows = len(frame["run_key"])
    except _READ_ERRORS as exc:
        raise _ChunkDamaged(f"unreadable: {_one_line(exc)}") from None
    if rows != int(parts[1]) or frame["run_key"].isna().any():
        raise _ChunkDamaged(f"{rows} rows where its name says {parts[1]}")
    return frame
