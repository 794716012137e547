"""Shared simulation parts the tasks build on: 2-D geometry, the LiDAR, the planar base, the safety stop,
batched camera rendering."""
