"""ament_python package `semiactive_suspension` (Python packages suspension_sim, suspension_ctrl, suspension_common).

The same file serves `colcon build` in a ROS 2 workspace and `pip install -e .` in the
project's virtual environment (see scripts/bootstrap.py for the venv's ros2-run layout).
"""
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "semiactive_suspension"
HERE = Path(__file__).parent


def tree(folder: str):
    """data_files entries installing ``folder`` under share/<package>/ keeping sub-folders."""
    entries = {}
    for path in sorted((HERE / folder).rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts:   # bytecode of a launch file run here
            rel = path.relative_to(HERE)
            entries.setdefault(str(Path("share") / PACKAGE / rel.parent), []).append(str(rel))
    return list(entries.items())


# Node executables (installed under lib/<package>/ for `ros2 run`) and offline tools.
NODES = {
    "simulator": "suspension_sim.nodes.simulator_node:main",
    "controller": "suspension_ctrl.nodes.controller_node:main",
    "vehicle_simulator": "suspension_sim.nodes.vehicle_simulator_node:main",
    "vehicle_controller": "suspension_ctrl.nodes.vehicle_controller_node:main",
    "passive_controller": "suspension_ctrl.nodes.controller_node:passive_main",
    "feb_controller": "suspension_ctrl.nodes.controller_node:feb_main",
    "mix1_controller": "suspension_ctrl.nodes.controller_node:mix1_main",
    "skyhook_controller": "suspension_ctrl.nodes.controller_node:skyhook_main",
    "groundhook_controller": "suspension_ctrl.nodes.controller_node:groundhook_main",
    "add_controller": "suspension_ctrl.nodes.controller_node:add_main",
    "sh_add_controller": "suspension_ctrl.nodes.controller_node:sh_add_main",
    "continuous_skyhook_controller": "suspension_ctrl.nodes.controller_node:continuous_skyhook_main",
    "continuous_groundhook_controller": "suspension_ctrl.nodes.controller_node:continuous_groundhook_main",
    "hybrid_controller": "suspension_ctrl.nodes.controller_node:hybrid_main",
    "clipped_lqr_controller": "suspension_ctrl.nodes.controller_node:clipped_lqr_main",
    "pdd_controller": "suspension_ctrl.nodes.controller_node:pdd_main",
    "recorder": "suspension_sim.nodes.recorder_node:main",
    "replay": "suspension_sim.nodes.replay_node:main",
    "live_view": "suspension_sim.nodes.live_view_node:main",
}
TOOLS = {
    "suspension_demo": "suspension_sim.demo:main",
    "suspension_run_offline": "suspension_sim.runner:main",
    "suspension_metrics": "suspension_sim.analysis.cli:metrics_main",
    "suspension_freq_response": "suspension_sim.analysis.cli:freq_response_main",
    "suspension_damper_curves": "suspension_sim.analysis.damper_curves:main",
    "suspension_matrix": "suspension_sim.analysis.cli:matrix_main",
    "suspension_fe_modal": "suspension_sim.fe.modal_report:main",
    "suspension_stress_report": "suspension_sim.stress.report:main",
    "suspension_bag_restore": "suspension_sim.bag.restore:main",
    "suspension_rerun": "suspension_sim.nodes.rerun_node:main",
    "suspension_study": "suspension_sim.study.cli:main",
}

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=["suspension_sim*", "suspension_ctrl*", "suspension_common*"]),
    package_data={"": ["*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        *tree("config"),
        *tree("launch"),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Semi-active suspension maintainers",
    maintainer_email="maintainers@semiactive-suspension.invalid",
    description="Semi-active suspension control in the loop (ROS 2)",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": [f"{k} = {v}" for k, v in {**NODES, **TOOLS}.items()]},
)
