"""Plant, roads, FE, bags and analysis of the semi-active suspension suite (no rclpy in the core)."""

__all__ = ["analysis", "bag", "demo", "fe", "fe_simulation", "nodes", "nonfinite", "plant", "plant_factory",
           "record_size", "road", "ros", "runner", "scenario", "simulation", "stepping", "stress", "study",
           "supervisor", "timing", "vehicle"]
