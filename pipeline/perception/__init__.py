"""Perception: the hand tracker and the `track` stage (MCAP -> frames.parquet)."""
