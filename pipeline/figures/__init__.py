"""Shared figure style: one colour per condition and group everywhere, publication defaults."""
