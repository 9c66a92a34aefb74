"""Stage: subjective."""
