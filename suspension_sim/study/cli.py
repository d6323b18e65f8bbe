"""``suspension_study``: run a study file (controllers x plants x road populations)."""
from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from suspension_common.params import config_names
from suspension_common.tool import tool_main
from .design import load_study
from .execution import (IN_PROCESS, LOCAL, MAX_RUNS_UNCONFIRMED, STEPPED_CHUNK_SIM_S, StudyInterrupted, StudyStopped,
                        run_study)

EPILOG = f"""shipped studies (config/studies): {', '.join(config_names('studies'))}

Re-running the same command resumes: runs already in --out are skipped. --scheduler
takes '{LOCAL}' (an embedded Dask LocalCluster, one worker per core unless --workers),
'{IN_PROCESS}' (no Dask) or the address of a running Dask scheduler, e.g.
tcp://10.0.0.5:8786 (started with `dask scheduler` and `dask worker ADDRESS`).
Before the runs it prints their count and an estimated time; a study of more than
{MAX_RUNS_UNCONFIRMED} runs starts only with --yes."""


@tool_main("suspension_study")
def main(argv: list[str] | None = None) -> int:
    """Run ``suspension_study``: load a study file, run (and resume) it, write results and report.

    Parameters
    ----------
    argv : list of str, optional
        ``suspension_study`` arguments (study, ``--out``, options); None: ``sys.argv[1:]``.

    Returns
    -------
    int
        0 once results (and report) are written; 2 for bad input, as every tool
        (:func:`~suspension_common.tool.tool_main`); 1 when the Dask scheduler is lost and 130 for Ctrl-C, each
        with one line saying how many runs are saved and the command that resumes.
    """
    ap = argparse.ArgumentParser(prog="suspension_study", description=__doc__, epilog=EPILOG,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study", help="study name (config/studies) or path to a study YAML")
    ap.add_argument("--out", type=Path, required=True, help="output folder (results, report, chunks)")
    ap.add_argument("--scheduler", default=LOCAL, help=f"{LOCAL} (default), {IN_PROCESS} or tcp://HOST:PORT")
    ap.add_argument("--workers", type=int, default=None, help="workers of the embedded LocalCluster "
                    "(default: one per core)")
    ap.add_argument("--chunk-seconds", type=float, default=STEPPED_CHUNK_SIM_S,
                    help="simulated seconds of stepped (FE-corner) runs per task (default %(default)g, about a "
                         "second of work; raise it on a large cluster so the scheduler and this process keep up)")
    ap.add_argument("--optimize", action="store_true",
                    help="first tune the controller of the study's 'optimize' section (differential evolution)")
    ap.add_argument("--no-report", action="store_true", help="write the results only")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--yes", action="store_true", help=f"start a study of more than {MAX_RUNS_UNCONFIRMED} runs")
    args = ap.parse_args(argv)
    resume = shlex.join(["suspension_study", *(sys.argv[1:] if argv is None else argv)])
    t0 = time.monotonic()
    try:
        study = load_study(args.study)
        table = run_study(study, args.out, args.scheduler, args.workers, optimize=args.optimize,
                          report=not args.no_report, progress=not args.quiet, chunk_sim_s=args.chunk_seconds,
                          max_runs=None if args.yes else MAX_RUNS_UNCONFIRMED)
    except StudyStopped as exc:
        print(f"suspension_study: {exc}; resume with: {resume}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        saved = f"{exc}" if isinstance(exc, StudyInterrupted) else f"finished runs are kept in {args.out}/chunks"
        print(f"\nsuspension_study: interrupted; {saved}; resume with: {resume}", file=sys.stderr)
        return 130
    print(f"[study] {len(table)} runs in {time.monotonic() - t0:.1f} s -> {args.out / 'results.parquet'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
