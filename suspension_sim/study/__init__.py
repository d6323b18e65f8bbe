"""Studies at scale: controllers x plants x road populations, executed on Dask (no rclpy).

Usage (the ``smoke`` study, its rows and report written under ``out/smoke``)::

    from suspension_sim.study import load_study, run_study
    table = run_study(load_study("smoke"), "out/smoke")

A study file (config/studies/*.yaml) names its factors; :func:`load_study` expands them
into runs, :func:`run_study` executes them (here, on an embedded LocalCluster or on any
Dask cluster by address), streams the rows to disk, resumes an interrupted study and
writes the trade-off report. A file with a ``vehicles`` section is a study of the full
vehicle (:mod:`.vehicle`).
"""
from .design import ControllerSetting, PlantVariant, RoadCase, RunSpec, Study, load_study
from .execution import IN_PROCESS, LOCAL, open_executor, run_study
from .store import load_results
from .vehicle import VehicleStudy

__all__ = ["ControllerSetting", "PlantVariant", "RoadCase", "RunSpec", "Study", "VehicleStudy", "load_study",
           "run_study", "load_results", "open_executor", "LOCAL", "IN_PROCESS"]
