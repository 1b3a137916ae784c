"""Where numba keeps the compiled kernels (``@njit(cache=True)``).

numba writes its cache into ``__pycache__`` beside each module; for a user who does not own the
install that fails on every jitted call ("cannot cache function ...: no locator available").
:func:`cache_dir` picks a user cache folder then, and the package sets ``NUMBA_CACHE_DIR`` to it
before anything imports numba (numba reads it once, at import).
"""

import os
import tempfile
from collections.abc import Mapping
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def _writable(folder: Path) -> bool:
    """A file can be created in ``folder`` (tried, not guessed from the mode bits: root, ACLs
    and read-only mounts all answer differently)."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def cache_dir(package_dir: Path, environ: Mapping[str, str]) -> Path | None:
    """The folder numba should cache in, or None where its default (``__pycache__`` beside
    the modules) works or ``NUMBA_CACHE_DIR`` is already set. The fallback is
    ``$XDG_CACHE_HOME/imu-emulator/numba`` (``~/.cache`` without it), else the temporary
    folder, per user."""
    if "NUMBA_CACHE_DIR" in environ:
        return None
    pycache = package_dir / "__pycache__"
    if _writable(pycache if pycache.is_dir() else package_dir):
        return None
    home = environ.get("XDG_CACHE_HOME") or os.path.join(environ.get("HOME", "~"), ".cache")
    for base in (Path(home).expanduser(), Path(tempfile.gettempdir())):
        folder = base / "imu-emulator" / f"numba-{os.getuid()}"
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if _writable(folder):
            return folder
    return None  # nowhere writable: numba's own error names the problem


def use_user_cache_if_needed() -> None:
    """Set ``NUMBA_CACHE_DIR`` for this process when the install is not writable."""
    folder = cache_dir(PACKAGE_DIR, os.environ)
    if folder is not None:
        os.environ["NUMBA_CACHE_DIR"] = str(folder)
