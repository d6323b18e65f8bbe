"""Offline ride/handling analysis: metrics, ISO 2631-1 weighting, frequency response, scenario matrix, reports.

Plain numpy/scipy; never imports rclpy, so it runs on bags and offline runs alike.
"""
