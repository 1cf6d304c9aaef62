"""A fitted set kept under a name of one's own (``moonraker sets --keep FITTED --as NAME``): the
same file, its values, model options and ``[fit]`` record unchanged, with a new name, title and a
note, in the user's folder (or another). A name that is already a set's is refused, so that a
fitted set never takes the place of a literature set, nor of another fitted one."""

from __future__ import annotations

import json
from pathlib import Path

from .._io import check_output_dir, write_text_atomic
from ..errors import MoonrakerError
from . import available_sets, load_set, user_dir


def renamed_set_text(text: str, name: str, title: str | None = None, note: str = "") -> str:
    """A set file's ``text`` under ``name`` (and ``title``, where given), with ``note`` put before
    its notes; everything else, the values and the records, as they are."""
    lines, noted = [], False
    for line in text.splitlines():
        if line.startswith("name = "):
            line = f"name = {json.dumps(name)}"
        elif line.startswith("title = ") and title:
            line = f"title = {json.dumps(title)}"
        elif line.startswith("notes = ") and note and line[len("notes = "):].startswith('"') \
                and not line.endswith('"""'):
            line, noted = f"notes = {json.dumps(note + ' ' + json.loads(line[len('notes = '):]))}", True
        lines.append(line)
    if note and not noted:  # no one-line notes to extend: a notes line after the name
        i = next(i for i, line in enumerate(lines) if line.startswith("name = "))
        lines.insert(i + 1, f"notes = {json.dumps(note)}")
    return "\n".join(lines) + "\n"


def keep_set(kind: str, source, name: str, *, title=None, note="", to=None) -> Path:
    """Write the set ``source`` (a name or file) of ``kind`` as ``name``: ``to`` (a folder; default
    the user's folder for ``kind``) / ``name``.toml, checked by loading it back. Refused, before
    anything is written: a name that is not letters, digits, '-' and '_', a name some set already
    has (built-in or the user's), a source that is not a fitted set. Returns the file written."""
    if not name or not all(ch.isalnum() or ch in "-_" for ch in name):
        raise MoonrakerError(f"--as {name!r}: a set name is letters, digits, '-' and '_'")
    if name in available_sets(kind):
        raise MoonrakerError(f"--as {name}: a {kind} set of that name exists ({available_sets(kind)[name]}); "
                             "choose another name (a kept set never replaces one)")
    src = load_set(kind, source)
    if src.meta.kind != "fitted":
        raise MoonrakerError(f"--keep {source}: a {src.meta.kind} set; only a fitted set is kept under a new name")
    folder = check_output_dir(Path(to) if to else user_dir(kind), "--to")
    path = folder / f"{name}.toml"
    if path.exists():
        raise MoonrakerError(f"--as {name}: {path} exists; choose another name")
    text = renamed_set_text(Path(src.meta.path).read_text(), name, title,
                            note or f"Kept as {name} from the fitted set {src.name}.")
    write_text_atomic(path, text)
    try:
        load_set(kind, path)
    except MoonrakerError:
        path.unlink()
        raise
    return path
