"""Plant, roads, FE, bags and analysis of the semi-active suspension suite (no rclpy in the core)."""
