"""Stage: ingest. Raw simulator logs -> validated canonical Parquet runs (METHOD.md section 2)."""

from pipeline.ingest.derive import derive_road_channels
from pipeline.ingest.ingest import Failure, IngestSummary, channel_sources, ingest_manifest, ingest_run
from pipeline.ingest.manifest import ManifestRun, read_manifest, read_participants
from pipeline.ingest.readers import read_log
from pipeline.ingest.units import UNITS, factor_to_si

__all__ = [
    "Failure", "IngestSummary", "ManifestRun", "UNITS", "channel_sources", "derive_road_channels",
    "factor_to_si", "ingest_manifest", "ingest_run", "read_log", "read_manifest", "read_participants",
]
