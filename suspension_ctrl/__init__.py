"""Semi-active damper control laws (compiled once with numba in law_kernels) and their ROS 2 nodes."""

__all__ = ["body_motion", "damper_model", "ecu_model", "estimator_pool", "failsafe", "filters", "frequency_estimator",
           "law_kernels", "laws", "measurements", "nodes", "registry", "sensor_ranges",
           "vehicle"]
