"""Stage: subjective (CARS and Van der Laan questionnaires, METHOD.md section 8).

Modules, in pipeline order: :mod:`.questionnaire` (read, validate, score), :mod:`.analysis`
(tests and descriptives), :mod:`.figures`, :mod:`.run` (``run_subjective``, the file edge) and
:mod:`.cli` (``hsc subjective``).
"""


def __getattr__(name):
    # Lazy, so that importing the CLI module (hsc --help) does not load pandas and matplotlib.
    if name == "run_subjective":
        from pipeline.subjective.run import run_subjective

        return run_subjective
    raise AttributeError(name)
