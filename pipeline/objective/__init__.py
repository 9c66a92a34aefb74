"""Stage: objective."""
