"""User-facing errors.

Every error a researcher can cause with their data or parameters is a :class:`PipelineError`:
the CLI prints it without a traceback and exits with status 2. The message names where the
problem is (file, row, column/channel) and what to do about it. A :class:`ResourceError` (disk
full, read-only folder, missing permission) is one too, and stops the whole stage at once. A
stop signal becomes :class:`Interrupted` (exit status 128 + signal number, as shells report).
"""

from __future__ import annotations

import errno
import signal
from pathlib import Path


class PipelineError(Exception):
    """An actionable error about inputs or parameters.

    Parameters
    ----------
    message : what is wrong.
    file : the file concerned, if any.
    row : 1-based data row (header excluded) or a row label, if any.
    column : column or channel name, if any.
    hint : what the user should do.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        row: int | str | None = None,
        column: str | None = None,
        hint: str | None = None,
    ) -> None:
        self.message = message
        self.file = None if file is None else str(file)
        self.row = row
        self.column = column
        self.hint = hint
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = []
        if self.file is not None:
            where.append(self.file)
        if self.row is not None:
            where.append(f"row {self.row}")
        if self.column is not None:
            where.append(f"column '{self.column}'")
        text = (": ".join([", ".join(where), self.message]) if where else self.message)
        if self.hint:
            text += f" -- {self.hint}"
        return text

    def __reduce__(self):
        # keep file/row/column/hint (and a subclass's fields) when the error crosses from a
        # worker process to the parent: the default pickling would call __init__(str) only
        return (_restore, (type(self), dict(self.__dict__)))


def _restore(cls: type, state: dict) -> PipelineError:
    err = cls.__new__(cls)
    err.__dict__.update(state)
    Exception.__init__(err, str(err))
    return err


# -- the machine, not the data ----------------------------------------------------------------
#: errno -> (what happened, what to do). Each concerns every file a stage writes, not one run.
RESOURCE_ERRNOS: dict[int, tuple[str, str]] = {
    errno.ENOSPC: ("no space left on device", "free disk space (or write elsewhere) and run the stage again"),
    errno.EDQUOT: ("disk quota exceeded", "free space within your quota and run the stage again"),
    errno.EROFS: ("read-only file system", "write to a writable folder (or remount it read-write) and run the stage again"),
    errno.EACCES: ("permission denied", "give yourself access to it and its folder (or write elsewhere) and run the stage again"),
    errno.EPERM: ("operation not permitted", "give yourself access to it and its folder (or write elsewhere) and run the stage again"),
}


class ResourceError(PipelineError):
    """The machine stops a stage (disk full, read-only folder, missing permission), not the data.

    Such an error concerns every output of the stage, so :func:`pipeline.parallel.map_runs`
    stops the whole pool at the first one, even when the per-run function catches errors to
    report them per run (see :func:`note_resource_error`).
    """

    def __init__(self, message: str, *, file: str | Path | None = None, hint: str | None = None,
                 errno_code: int | None = None) -> None:
        self.errno_code = errno_code
        super().__init__(message, file=file, hint=hint)


def resource_error(err: OSError, path: str | Path | None = None, action: str = "cannot write") -> ResourceError | None:
    """The :class:`ResourceError` an ``OSError`` stands for, or None if it is not about resources.

    Example: ``resource_error(OSError(errno.ENOSPC, "No space left on device"), "out/a.csv")``
    -> ``out/a.csv: cannot write: no space left on device -- free disk space ...``.
    """
    if isinstance(err, ResourceError):
        return err
    known = RESOURCE_ERRNOS.get(getattr(err, "errno", None) or -1)
    if known is None:
        return None
    what, hint = known
    where = path if path is not None else (err.filename or None)
    return ResourceError(f"{action}: {what}", file=where, hint=hint, errno_code=err.errno)


_NOTED: list[ResourceError] = []


def note_resource_error(err: ResourceError) -> ResourceError:
    """Remember that this process met ``err`` (read back by :func:`take_resource_error`); returns it.

    A per-run function may catch every error of a run to report it with the run; a full disk
    is not the run's fault, and the pool re-raises what was noted once the function returns.
    """
    _NOTED.append(err)
    return err


def take_resource_error() -> ResourceError | None:
    """The first resource error noted since the last call (and forget them all)."""
    first = _NOTED[0] if _NOTED else None
    _NOTED.clear()
    return first


class MissingExtra(ResourceError):
    """An optional dependency the command needs is not installed (the installation, not the data).

    One line naming the extra to install, e.g. ``reading MATLAB v7.3 logs needs h5py: pip install
    "hsc-pipeline[mat]"``. A :class:`ResourceError`, so it stops the whole stage at once even
    inside a per-run function that reports its run's errors (every run would fail alike).
    """

    def __init__(self, what: str, module: str, extra: str) -> None:
        self.module = module
        self.extra = extra
        super().__init__(f'{what} needs {module}: pip install "hsc-pipeline[{extra}]"')


def need_extra(module: str, extra: str, what: str):
    """Import and return ``module``, or raise (and note) :class:`MissingExtra` naming ``extra``.

    Example: ``h5py = need_extra("h5py", "mat", "reading MATLAB v7.3 logs")``.
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise note_resource_error(MissingExtra(what, module, extra)) from None


class Interrupted(KeyboardInterrupt):
    """A stop signal (SIGTERM, SIGHUP) turned into an exception, so that cleanup code runs.

    A subclass of KeyboardInterrupt: code that cleans up after Ctrl-C cleans up after these.
    ``exit_status`` is the shell's convention, 128 + the signal number (SIGTERM: 143).
    """

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


#: ``hsc`` commands running in this process, outermost first (``hsc run`` calls each stage's
#: ``main``); kept here, not in pipeline.cli, which ``python -m`` imports a second time.
RUNNING_COMMANDS: list[str] = []
#: Signals that stop a command cleanly: their handler raises :class:`pipeline.errors.Interrupted`.
_STOP_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")


def install_stop_handlers():
    """Make SIGINT/SIGTERM/SIGHUP raise :class:`Interrupted` (once) in the main thread; returns an undo.

    Raising (rather than dying at once) lets every ``finally`` run: the worker pool is stopped
    and temporary files are removed. Only the outermost ``hsc`` command installs them.
    """
    import threading

    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    previous = {}

    def stop(signum, frame):  # noqa: ARG001
        for sig in previous:  # a second Ctrl-C must not abort the cleanup the first one started
            signal.signal(sig, signal.SIG_IGN)
        raise Interrupted(signum)

    for name in _STOP_SIGNALS:
        sig = getattr(signal, name, None)
        if sig is None:
            continue
        current = signal.getsignal(sig)
        # a signal the caller chose to ignore (nohup, a background job's SIGINT) stays ignored
        if current in (signal.SIG_DFL, signal.default_int_handler):
            previous[sig] = current
            signal.signal(sig, stop)

    def undo():
        for sig, handler in previous.items():
            signal.signal(sig, handler)

    return undo


def os_error_text(err: OSError) -> str:
    """One line for an ``OSError`` that reached the CLI: the path, what happened, what to do."""
    found = resource_error(err, action="cannot access" if err.errno in (errno.EACCES, errno.EPERM) else "cannot write")
    if found is not None:
        return str(found)
    where = f"{err.filename}: " if err.filename else ""
    code = errno.errorcode.get(err.errno or -1, type(err).__name__)
    return f"{where}{err.strerror or err} ({code})"
