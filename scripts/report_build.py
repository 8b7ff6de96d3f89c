"""The report folder, written whole or not at all (scripts/report.py): `Build` makes it in a
sibling temporary folder that replaces the old report only once complete; `writing` opens its
files, any OS error a WriteError naming the file (exit 1, the previous report left as it was);
`previous_of` and `reuse` link a file the old report already holds into the new one."""

import contextlib
import ctypes
import errno
import os
import re
import shutil
import socket
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402


class WriteError(Exception):
    """A report file that could not be written (a full disk, a read-only folder, ...): the file
    as the report names it and the OS error. The report stops (exit 1) and the previous report
    is left as it was (`Build`)."""

    def __init__(self, path, error):
        super().__init__(path, error)
        self.path, self.error = Build.final_name(path), error

    def __str__(self):
        return (f"cannot write {self.path}: {self.error.strerror or self.error}; the previous "
                "report is left as it was")


@contextlib.contextmanager
def writing(path, mode="w"):
    """A file of the report opened for writing; any OS error while it is opened, written or
    closed is a WriteError naming it."""
    try:
        f = open(path, mode, **({} if "b" in mode else {"encoding": "utf-8"}))
    except OSError as e:
        raise WriteError(path, e) from None
    try:
        with f:
            yield f
    except OSError as e:
        raise WriteError(path, e) from None


class Build:
    """A report folder built whole or not at all, as chdqn writes its run folders: every file
    goes to a sibling temporary folder (.<name>.tmp-<host>-<pid>), which replaces the report folder
    (refused, InputError, unless it is empty or a report: a report.md and no folders) only once
    it is complete (an atomic exchange where the kernel has one, renameat2, else two
    renames); on any error it is removed and the previous report stays as it was. Figures that
    the previous report already holds are linked from it, not drawn again."""

    active = {}   # temporary folder -> the report folder it is built for

    def __init__(self, final):
        self.given = final
        self.final = os.path.realpath(final) if os.path.islink(final) else os.path.abspath(final)
        parent, name = os.path.split(self.final)
        host = socket.gethostname()
        self.tmp = os.path.join(parent, f".{name}.tmp-{host}-{os.getpid()}")
        # this host's only: a report on another node of a shared file system may be running
        self._stale = re.compile(rf"^\.{re.escape(name)}\.tmp-{re.escape(host)}-(\d+)(\.old)?$")
        if os.path.isdir(self.final):   # replaced whole: it must be a report, not a sweep
            entries = os.listdir(self.final)
            folders = [e for e in entries if os.path.isdir(os.path.join(self.final, e))]
            if folders or (entries and "report.md" not in entries):
                raise cr.InputError(f"{final}: not a report folder (it holds "
                                    f"{'folders' if folders else 'no report.md'}): refusing to "
                                    "replace it; give another --out")
        try:
            os.makedirs(parent, exist_ok=True)
            self._remove_stale(parent)
            if os.path.exists(self.tmp):
                shutil.rmtree(self.tmp)
            os.mkdir(self.tmp)
        except OSError as e:
            raise WriteError(self.tmp, e) from None
        Build.active[self.tmp] = self.final

    def _remove_stale(self, parent):
        """Temporary folders of reports that died before finishing (their process is gone)."""
        for entry in os.listdir(parent):
            m = self._stale.match(entry)
            if not m or int(m.group(1)) == os.getpid():
                continue
            try:
                os.kill(int(m.group(1)), 0)
                continue   # still building
            except ProcessLookupError:
                shutil.rmtree(os.path.join(parent, entry), ignore_errors=True)
            except OSError:
                continue

    @staticmethod
    def final_name(path):
        """A path in a temporary folder as the report folder's file it stands for."""
        for tmp, final in Build.active.items():
            if path == tmp or path.startswith(tmp + os.sep):
                return final + path[len(tmp):]
        return path

    def commit(self):
        """The complete new report in place of the old one; the old one removed."""
        old = self.tmp   # where the old report is once the new one is in place
        try:
            if not os.path.isdir(self.final):
                os.rename(self.tmp, self.final)
            elif not _exchange(self.tmp, self.final):
                old = self.tmp + ".old"   # no exchange: for a moment there is no report folder
                os.rename(self.final, old)
                try:
                    os.rename(self.tmp, self.final)
                except OSError:
                    os.rename(old, self.final)
                    raise
        except OSError as e:
            self.abandon()
            raise WriteError(self.final, e) from None
        Build.active.pop(self.tmp, None)
        shutil.rmtree(old, ignore_errors=True)

    def abandon(self):
        shutil.rmtree(self.tmp, ignore_errors=True)
        Build.active.pop(self.tmp, None)


def _exchange(a, b):
    """Swaps two paths atomically (Linux renameat2 RENAME_EXCHANGE); False where the C library
    or the file system has no such call (the caller renames twice)."""
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), b)


def previous_of(stem):
    """Where the report folder being replaced holds the file stem `stem` of the one being built
    (None outside a Build)."""
    final = Build.final_name(stem)
    return final if final != stem else None


def reuse(previous, stem, exts):
    """previous.<ext> into the report being built as stem.<ext>: a hard link, else a copy."""
    for ext in exts:
        src, dst = f"{previous}.{ext}", f"{stem}.{ext}"
        try:
            try:
                os.link(src, dst)
            except OSError:
                shutil.copyfile(src, dst)
        except OSError as e:
            raise WriteError(dst, e) from None
