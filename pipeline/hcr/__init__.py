"""Stage: hcr."""
