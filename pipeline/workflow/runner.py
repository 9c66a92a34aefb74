"""``hsc run``: the stages of the graph in order, each skipped while its record says it is up to date.

Apart from :mod:`pipeline.workflow.stages` (the graph), because running a stage calls the
command line (:func:`pipeline.cli.main`), which itself reads the graph: one module doing both
would close an import circle.

The record of what ran is dvc.lock in a DVC project, .hsc/lock.yaml elsewhere
(pipeline.workflow.record): a stage is up to date when its entry holds its command, the params
it reads and the MD5 of every dependency and output as they are now. A stage's entry is dropped
before it starts and written only when it succeeded, so a run killed (SIGKILL, Ctrl-C, power
loss) in the middle of a stage leaves it unrecorded and the next ``hsc run`` re-runs it; a
truncated, edited, removed or added output file is named and its stage re-runs.
"""

from __future__ import annotations

import shlex
import time

from pipeline.cache import DigestRecord
from pipeline.errors import PipelineError
from pipeline.workflow import stages as graph
from pipeline.workflow.stages import DIGESTS, Stage, write_code_stamps

def run_pipeline(params, params_path: str, only: list[str] | None = None, force: bool = False,
                 log=print) -> list[str]:
    """Run the stages in order (all, or ``only`` those named); returns the names that ran.

    ``params`` is read once, by the caller, and handed to every stage: each stage runs on
    those values and is recorded under them (never under a params file changed meanwhile).
    A stage is skipped when :func:`pipeline.workflow.record.problems` finds nothing. Otherwise
    its entry is dropped, the stage runs and, only if it succeeds, it is recorded. A failing
    stage stops the run and leaves every earlier output in place; its own outputs are the
    previous ones (all writes are atomic) and it has no entry, so the next run tries it again.
    """
    from pipeline.workflow import record as rec
    from pipeline.workflow.failed import clear_failed

    hashes = rec.Hashes()
    lock = rec.lock_path(params_path)
    entries = rec.read_lock(lock)
    ran = []
    selected = [s for s in graph.stages_for(params) if not only or s.name in only or s.name == "code"]
    code_digests = DigestRecord(DIGESTS)
    try:
        for stage in selected:
            used = rec.used_sections(params, stage.params)
            if stage.name == "code":
                write_code_stamps(params, code_digests)  # a stamp is rewritten only when that stage's code changed
                if rec.problems(stage, entries.get("code"), used, params_path, hashes):
                    rec.record(stage, params, params_path, hashes, log)
                continue
            problems = [] if not force else ["--force"]
            problems = problems or rec.problems(stage, entries.get(stage.name), used, params_path, hashes)
            if not problems:
                log(f"[{stage.name}] up to date")
                clear_failed(stage.name)
                continue
            if entries.get(stage.name) is not None and not force:
                more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
                log(f"[{stage.name}] {problems[0]}{more}: re-running")
            rec.drop_entry(lock, stage.name)  # not complete until it says so again
            _run_stage(stage, params, params_path, log)
            hashes.forget()
            rec.record(stage, params, params_path, hashes, log)
            ran.append(stage.name)
    finally:
        hashes.save()
        code_digests.save()
    return ran


def _run_stage(stage: Stage, params, params_path: str, log) -> None:
    from pipeline.cli import main as hsc_main

    log(f"[{stage.name}] {stage.cmd}")
    t0 = time.perf_counter()
    # the params loaded once for the whole run, not the file again (it may have changed since)
    status = hsc_main(["--params", params_path, *shlex.split(stage.cmd)[1:]], params=params)
    if status != 0:
        raise PipelineError(f"stage '{stage.name}' failed (exit status {status}); earlier outputs are intact",
                            hint="fix the error above and run `hsc run` again: finished stages are not redone")
    log(f"[{stage.name}] done in {time.perf_counter() - t0:.1f} s")
