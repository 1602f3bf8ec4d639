"""Output paths checked before a script starts its work, so a bad --out or --video is one line at once
and not an error after minutes of simulation."""

import os
import tempfile


def is_folder_name(text: str) -> bool:
    """A name that joined to a folder makes one entry inside it: no separator, not '.', '..' or empty (a
    run's or a label's folder would land elsewhere, or be the folder itself)."""
    return bool(text) and "/" not in text and os.sep not in text and text not in (os.curdir, os.pardir)


def _nearest_existing(path: str) -> str:
    path = os.path.abspath(path)
    while not os.path.exists(path):
        path = os.path.dirname(path)
    return path


def check_folder(path: str, what: str):
    """`path` can take files: a folder, or nothing yet under a writable folder (made when written).
    ValueError naming `what` (e.g. "--out") otherwise."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f"{what} {path} is a file, not a folder")
    base = _nearest_existing(path)
    if not os.path.isdir(base):
        raise ValueError(f"{what} {path}: {base} is a file, not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise ValueError(f"{what} {path}: {base} is not writable")
    try:  # os.access says yes to root everywhere, and to folders no file can be made in (/proc)
        os.rmdir(tempfile.mkdtemp(dir=base, prefix=".write_check_"))
    except OSError as err:
        raise ValueError(f"{what} {path}: nothing can be written in {base} ({err.strerror})") from None


def check_file(path: str, what: str):
    """`path` can be written as a file: not a folder, writable if it exists, its folder as `check_folder`."""
    if os.path.isdir(path):
        raise ValueError(f"{what} {path} is a folder, not a file")
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise ValueError(f"{what} {path} is not writable")
    check_folder(os.path.dirname(os.path.abspath(path)), what)
