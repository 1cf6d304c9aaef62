"""``moonraker sets``: the parameter sets there are (built-in and the user's), and the user files
that are not valid sets, each with the reason; ``--keep FITTED --as NAME`` keeps a fitted set
under a name of one's own (:mod:`moonraker_mj.parameters.keep`)."""

from __future__ import annotations

import json

from ..errors import MoonrakerError
from ..parameters import available_sets, builtin_dir, domain_to_file, load_set, user_dir, user_dir_problem
from ..parameters.keep import keep_set
from .common import say


def add_parsers(sub) -> None:
    s = sub.add_parser("sets", help="list the parameter sets (built-in and user)")
    s.add_argument("--kind", choices=["soil", "wheel", "rover"])
    s.add_argument("--json", action="store_true")
    s.add_argument("--keep", default=None, metavar="FITTED",
                   help="keep a fitted set (name or file; of --kind, default soil) under a name of one's own, "
                        "with --as NAME: the same values, options and fit record, in the user's folder")
    s.add_argument("--as", dest="as_name", default=None, metavar="NAME", help="the kept set's name (with --keep)")
    s.add_argument("--title", default=None, help="the kept set's title (with --keep; default: the fitted set's)")
    s.add_argument("--to", default=None, metavar="DIR", help="where the kept set goes (default: the user's folder)")
    s.set_defaults(func=cmd_sets)


def cmd_sets(args) -> int:
    if args.keep is not None or args.as_name is not None:
        return _keep(args)
    listing, invalid = _set_listing([args.kind] if args.kind else ["soil", "wheel", "rover"])
    say([json.dumps({**listing, "invalid": invalid})] if args.json else _listing_lines(listing, invalid))
    return 0


def _keep(args) -> int:
    """``--keep FITTED --as NAME``: the fitted set written under the new name (refused, with the
    reason, where a flag is missing or the name is taken)."""
    if args.keep is None or args.as_name is None:
        raise MoonrakerError("--keep FITTED and --as NAME go together: e.g. moonraker sets --keep "
                             "cmu-lab-sand-fit-1765cbb6 --as our-lab-sand")
    path = keep_set(args.kind or "soil", args.keep, args.as_name, title=args.title, to=args.to)
    say([json.dumps({"kept": args.as_name, "path": str(path)})] if args.json else [f"kept {args.keep} as "
        f"{args.as_name}: {path}"])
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
    """A fit record in words: its verdict (χ²/dof), the wheel it was fitted with and its data's range
    per quantity (none for no record)."""
    if not fit:
        return []
    parts = [f"{fit['verdict']}" + (f" (χ²/dof {fit['chi2_per_dof']:.3g})" if "chi2_per_dof" in fit else "")
             ] if "verdict" in fit else []
    if "wheel" in fit:  # the wheel it was fitted with (its name, before the geometry)
        parts.append(f"wheel {fit['wheel'].split(':')[0]}")
    return parts + [f"{k} {lo:.4g} to {hi:.4g}" for k, (lo, hi) in fit.get("domain", {}).items()]
