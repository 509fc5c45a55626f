"""Writing output files safely: never clobber unasked, never leave half a file."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any, Callable

from scatterlab.errors import ScatterLabError


def check_writable(path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Return ``path`` as a Path, or raise if it exists (unless ``overwrite``) or its folder is missing."""
    target = Path(path)
    if target.exists() and not overwrite:
        raise ScatterLabError(f"{target} already exists; pass --overwrite (in Python: overwrite=True) to replace it")
    if target.is_dir():
        raise ScatterLabError(f"{target} is a directory, not a file")
    if not target.parent.is_dir():
        raise ScatterLabError(f"folder {target.parent} does not exist")
    return target


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomically(path: str | os.PathLike, write: Callable[[Path], None], *, overwrite: bool = False) -> Path:
    """Call ``write(tmp_path)`` on a temporary file beside ``path``, then rename it into place.

    The temporary file keeps ``path``'s suffix so format-sniffing writers (matplotlib,
    imageio) pick the right format.
    """
    target = check_writable(path, overwrite=overwrite)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; give the file ordinary permissions
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
    return target


def output_folder(folder: str | os.PathLike, names: list[str], overwrite: bool = False) -> Path:
    """The output folder, created if missing; refuses to replace any of ``names`` without ``overwrite``."""
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise ScatterLabError(f"{path} exists and is not a folder")
    existing = [name for name in names if (path / name).exists()]
    if existing and not overwrite:
        raise ScatterLabError(f"{path / existing[0]} exists (use --overwrite to replace it)")
    path.mkdir(parents=True, exist_ok=True)
    return path


def write_json(path: str | os.PathLike, data: Any, *, overwrite: bool = False, indent: int = 2) -> Path:
    """Write ``data`` as indented JSON (UTF-8, a final newline), atomically, never replacing a file unasked."""
    import json

    text = json.dumps(data, indent=indent) + "\n"
    return write_atomically(path, lambda tmp: tmp.write_text(text, encoding="utf-8"), overwrite=overwrite)


def read_json(path: str | os.PathLike, what: str) -> Any:
    """Parsed JSON of ``path``; a missing file or bad JSON is one clear error naming ``what`` and the place."""
    import json

    source = Path(path)
    try:
        text = source.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScatterLabError(f"cannot read {what} {source}: {exc.strerror or exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScatterLabError(f"{source} is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}") from None


#: The PNG text chunk that marks a denoised preview (:func:`scatterlab.render.io.write_preview_png`).
PREVIEW_KEY = "ScatterLab"
PREVIEW_VALUE = "denoised preview (Open Image Denoise): for looking only, never for compare or fit"


def refuse_preview(path: str | os.PathLike) -> None:
    """Raise if ``path`` is a PNG marked as a denoised preview: a denoiser's output is biased, so measuring
    against a photograph must use the raw render."""
    if Path(path).suffix.lower() != ".png":
        return
    from PIL import Image

    try:
        with Image.open(path) as image:
            marked = image.text.get(PREVIEW_KEY) == PREVIEW_VALUE
    except OSError:
        return  # not readable as a PNG: the image loader says why
    if marked:
        raise ScatterLabError(f"{path} is a denoised preview; compare and fit need the raw render "
                              "(the .exr or .png written beside it)")
