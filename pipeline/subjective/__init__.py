"""Stage: subjective (CARS and Van der Laan questionnaires, METHOD.md section 8).

Modules, in pipeline order: :mod:`.sources` (the one reader of the experiment's participants
and answers, those added with ``hsc add-participant`` included), :mod:`.questionnaire` (read,
validate, score one file), :mod:`.config` (the section and the Friedman factor), :mod:`.analysis`
(tests and descriptives), :mod:`.figures`, :mod:`.tables` (``run_subjective``, the file edge),
:mod:`.stage` (``run(params, paths)``, the entry) and :mod:`.cli` (``hsc subjective``: options only).
"""


from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {"pipeline.subjective.tables": ["run_subjective"]})
