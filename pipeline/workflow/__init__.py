"""Orchestration: the stage graph (``hsc run`` and ``dvc.yaml``), adding participants,
counterbalancing schedules."""
