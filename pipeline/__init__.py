"""hsc-pipeline: from raw driving-simulator logs of haptic-shared-control experiments to
the statistics and figures of a paper.

Stages live in sub-packages named after them (``ingest``, ``segment``, ``classify``, ``hcr``,
``metrics``, ``stats``, ``subjective``, ``objective``, ``sim``, ``synth``, ``report``); each
exposes plain functions, and a thin ``cli`` module registers its ``hsc`` sub-command.
"""

__version__ = "0.1.0"
