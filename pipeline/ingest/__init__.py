"""Stage: ingest. Raw simulator logs -> validated canonical Parquet runs (METHOD.md section 2).

Public names are imported on first use (pipeline._lazy).
"""

from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    'pipeline.ingest.derive': ['derive_road_channels'],
    'pipeline.ingest.canonical': ['Failure', 'IngestSummary', 'channel_sources', 'ingest_manifest', 'ingest_run'],
    'pipeline.ingest.manifest': ['ManifestRun', 'read_manifest', 'read_participants'],
    'pipeline.ingest.readers': ['read_log'],
    'pipeline.ingest.units': ['UNITS', 'factor_to_si'],
})
