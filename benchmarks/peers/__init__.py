"""Peer implementations of drone2d, written without torchrl_nav, for the throughput benchmark."""
