"""Stage: subjective (CARS and Van der Laan questionnaires, METHOD.md section 8).

Modules, in pipeline order: :mod:`.questionnaire` (read, validate, score), :mod:`.analysis`
(tests and descriptives), :mod:`.figures`, :mod:`.run` (``run_subjective``, the file edge) and
:mod:`.cli` (``hsc subjective``).
"""


from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {"pipeline.subjective.run": ["run_subjective"]})
