"""``moonraker sets``: the parameter sets there are (built-in and the user's), and the user files
that are not valid sets, each with the reason."""

from __future__ import annotations

import json

from ..errors import MoonrakerError
from ..parameters import available_sets, builtin_dir, domain_to_file, load_set, user_dir, user_dir_problem
from .common import say


def add_parsers(sub) -> None:
    s = sub.add_parser("sets", help="list the parameter sets (built-in and user)")
    s.add_argument("--kind", choices=["soil", "wheel", "rover"])
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_sets)


def cmd_sets(args) -> int:
    listing, invalid = _set_listing([args.kind] if args.kind else ["soil", "wheel", "rover"])
    say([json.dumps({**listing, "invalid": invalid})] if args.json else _listing_lines(listing, invalid))
    return 0


def _set_listing(kinds) -> tuple[dict, list]:
    """({kind: [set]}, [invalid file]) of each kind: a bad user file does not hide the other sets;
    it is listed as invalid with the reason, and so is a user file shadowing a built-in set."""
    listing, invalid = {}, []
    if user_dir_problem():  # no user set is read: said, not silently an empty folder
        invalid.append({"kind": None, "name": None, "path": str(user_dir()), "error": user_dir_problem()})
    for k in kinds:
        listing[k] = []
        for name, path in available_sets(k).items():
            try:
                s = load_set(k, path)
            except (MoonrakerError, OSError) as e:  # one bad user file must not hide the other sets
                reason = str(e.strerror or e) if isinstance(e, OSError) else str(e)
                reason = reason.removeprefix(f"{path}: ")
                invalid.append({"kind": k, "name": name, "path": str(path), "error": reason})
                continue
            item = {"name": name, "kind": s.meta.kind, "title": s.meta.title, "path": str(path)}
            if s.meta.fit:  # a fitted set's record: the verdict on its fit and its data's range (file units)
                item["fit"] = _fit_listing(s.meta.fit)
            listing[k].append(item)
        for path in sorted(user_dir(k).glob("*.toml")) if user_dir(k).is_dir() else ():
            if (builtin_dir(k) / path.name).is_file():
                invalid.append({"kind": k, "name": path.stem, "path": str(path),
                                "error": f"shadows the built-in set {path.stem!r}; rename the file"})
    return listing, invalid


def _fit_listing(fit: dict) -> dict:
    """A set's fit record as ``moonraker sets`` shows it: the domain back in its file's units."""
    return {**{k: v for k, v in fit.items() if k != "domain"}, "domain": domain_to_file(fit.get("domain", {}))}


def _listing_lines(listing: dict, invalid: list) -> list[str]:
    """The listing in words: per kind, a line per set (and its fit), then the invalid files."""
    lines = [f"BAD  {it['error']}" for it in invalid if it["kind"] is None]
    for kind, items in listing.items():
        lines.append(f"{kind}:")
        for it in items:
            lines.append(f"  {it['name']:20s} {it['kind']:10s} {it['title']}")
            parts = _fit_parts(it.get("fit"))
            if parts:  # an empty [fit] table says nothing
                lines.append(f"  {'':20s} {'':10s} fit: {'; '.join(parts)}")
        lines += [f"  BAD  {it['path']}: {it['error']}" for it in invalid if it["kind"] == kind]
    return lines


def _fit_parts(fit) -> list[str]:
    """A fit record in words: its verdict (χ²/dof) and its data's range per quantity (none for no record)."""
    if not fit:
        return []
    parts = [f"{fit['verdict']}" + (f" (χ²/dof {fit['chi2_per_dof']:.3g})" if "chi2_per_dof" in fit else "")
             ] if "verdict" in fit else []
    return parts + [f"{k} {lo:.4g} to {hi:.4g}" for k, (lo, hi) in fit.get("domain", {}).items()]
