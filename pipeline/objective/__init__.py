"""Stage: objective -- mixed ANOVAs of the objective measures of the haptic session (METHOD.md section 8)."""
