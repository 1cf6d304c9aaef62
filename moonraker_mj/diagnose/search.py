"""The search a diagnosis runs over cause sets: how many causes, which, in what order.

By default on one-wheel data (:data:`ONE_WHEEL_PLAN`) the number of causes is decided by the
evidence, not fixed: a forward search with a beam of three adds causes while each is significant
(ΔBIC ≥ 10) and lowers the held-out error; swaps then replace causes the path committed to early,
and a backward check drops those the later ones made superfluous. That is one *pass*; the next
starts from the previous pass's set and searches forward again (a cause dropped or swapped out can
leave room for one the first pass's path did not reach), until a pass changes nothing. Every
forward step and swap screens its candidates by Gauss–Newton steps on the parent's Jacobian and
fits only the leading ones (:mod:`.linearised`), which is what makes the whole procedure take
minutes on real data. The options only make it cheaper: a narrower beam, fewer causes, no swaps,
no backward check, one pass. Traverses keep the greedy search of at most three causes (every
evaluation simulates every run), their single causes screened by one Gauss–Newton step each from
the base model under the correlated-noise likelihood (:mod:`.traverse_screen`).

Where the data's soil set is itself a fitted one (the sand known from another wheel's data), the
search runs in *stages* (:func:`stages_for`): first the causes that belong to the new wheel and its
test (grouser effectiveness, slip radius, rim geometry; the rig's load and the sinkage gauge),
then, from that set, every cause, so that a soil cause joins only where the evidence still asks for
it after the wheel's own have been fitted.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from .catalogue import WHEEL_AND_TEST_CAUSES
from .fitting import Fit
from .selection import cross_validate_fit, forward_search, prune as prune_set, significant_over, swap_refine, \
    within_noise
from .start import refit_start

MAX_PASSES = 5  # the most passes (forward search, swaps, backward check) a search makes


@dataclass(frozen=True)
class SearchPlan:
    """How the search runs: the cause sets of each size the forward search keeps (``beam``), the
    most causes combined (``max_causes``; None: as many as the evidence supports), the swaps and
    the backward check, the most passes, the stages (lists of cause names searched in turn
    before the whole catalogue; empty: the whole catalogue at once), and whether candidates are
    screened (:mod:`.linearised`; False: each fitted to convergence and held out by folds fitted so,
    the same search at several times the cost, what a benchmark compares the screening with; a
    traverse's single causes are screened by :mod:`.traverse_screen` either way)."""

    beam: int = 3
    max_causes: int | None = None
    swap: bool = True
    prune: bool = True
    passes: int = MAX_PASSES
    stages: tuple = ()
    screen: bool = True


ONE_WHEEL_PLAN = SearchPlan()
TRAVERSE_PLAN = SearchPlan(beam=1, max_causes=3, swap=False, prune=False, passes=1)
# the cheapest search (`moonraker diagnose --quick`): greedy, at most three causes, one pass
QUICK = {"max_causes": 3, "beam": 1, "swap": False, "prune": False, "passes": 1}


def search_plan(kind, *, beam=None, max_causes=None, swap=None, prune=None, passes=None, stages=(),
                screen=None) -> SearchPlan:
    """The plan for data of ``kind`` ("one_wheel", "traverse"): its default (:data:`ONE_WHEEL_PLAN`,
    :data:`TRAVERSE_PLAN`) with the options given (None: the default's)."""
    plan = ONE_WHEEL_PLAN if kind == "one_wheel" else TRAVERSE_PLAN
    given = {"beam": beam, "max_causes": max_causes, "swap": swap, "prune": prune, "passes": passes,
             "screen": screen}
    return replace(plan, stages=tuple(stages), **{k: v for k, v in given.items() if v is not None})


def stages_for(problem, causes) -> tuple:
    """The stages of a search from a known soil: where the problem's soil set (the data's, or the
    one ``diagnose(start_from=...)`` put in its place) is a fitted one, first the candidate causes
    that belong to the wheel and its test (:data:`catalogue.WHEEL_AND_TEST_CAUSES`), then all;
    else none (one stage: a literature soil is not known from data, every cause is searched at once)."""
    fitted = problem.soil.meta.kind == "fitted"
    first = tuple(c.name for c in causes if c.name in WHEEL_AND_TEST_CAUSES)
    return (first,) if fitted and first and len(first) < len(causes) else ()


@dataclass
class Selection:
    """What the search selected: the ``final`` fit (None: no significant cause), the ``selected``
    path to it, the ``root`` single it starts from, whether any cause was ``significant``, and the
    start set's record, the swaps, the drops and the passes made."""

    final: Fit | None
    selected: list
    significant: bool
    root: Fit | None = None
    started: dict | None = None
    swaps: list = field(default_factory=list)
    pruned: list = field(default_factory=list)
    passes: list = field(default_factory=list)


def run_search(problem, causes, singles, base, plan: SearchPlan, seed, say, tick=None) -> Selection:
    """Fit and select: the stages of ``plan`` in turn (one, the whole catalogue, by default), each
    from its best single where that is significant (and the set alone where it explains the data
    to within noise), else in passes (:func:`run_passes`); a later stage continues from the set
    the earlier left, unless that set explains the data to within noise. Then the start set
    (``seed``: causes and values of a previous diagnosis) where given. ``say`` is told each step
    taken, ``tick`` each candidate screened, fitted and held out on the way.

    A cause needs strong evidence (ΔBIC) and something to explain: where the base model is already
    within the noise, a BIC gain is the residuals' correlation taken for evidence. A traverse's
    errors are a random walk, not independent samples: as independent, a 1 % grouser scale
    "explained" replayed encoder noise with ΔBIC 36 at χ²/point 1.09; with the correlated-noise
    likelihood (TraverseProblem.noise_fit) it has ΔBIC 3. The within-noise condition is kept as
    a second line of defence (and is what one-wheel data, independent rows, rely on). Only the
    causes with a single are searched: a traverse's screening leaves out those its runs cannot move
    (:func:`traverse_screen.screen_causes`), and where that is every cause nothing is selected, the
    start set included."""
    sel = Selection(None, [], False)
    if not singles:
        return sel
    causes = [c for c in causes if any(f.causes == (c,) for f in singles)]
    final = None
    for stage in (*plan.stages, None):
        allowed = causes if stage is None else [c for c in causes if c.name in stage]
        if final is None:
            own = [f for f in singles if f.causes[0] in allowed]
            if not own or not significant_over(base, own[0]):
                continue
            sel.significant = True
            if _within_noise(own[0]):
                final, sel.selected = own[0], [own[0]]
                break
            for f in own[: plan.beam]:  # the roots of the forward search are cross-validated
                if f.cv_error is None:
                    cross_validate_fit(problem, f)
            roots = own
        elif _within_noise(final):
            break
        else:
            roots = [final]
        final, sel.selected = run_passes(problem, allowed, roots, base, plan, sel, say, stage, tick)
    sel.final = final
    if seed is not None:
        sel.final, sel.selected, sel.started = refit_start(problem, seed, singles, base, sel.final, sel.selected, say)
        sel.significant = sel.significant or sel.started["taken"]
    sel.root = _root(sel, singles)
    return sel


def run_passes(problem, causes, roots, base, plan: SearchPlan, sel: Selection, say, stage=None, tick=None):
    """Passes of the search over ``causes`` from ``roots`` (singles in BIC order, or a set found
    before): the forward search, then the swaps (where the set is beyond noise) and the backward
    check, as ``plan`` asks; the next pass searches forward from the set the last one left, until
    a pass adds nothing, the set is within noise, or it is a set seen before. Continues the
    selection path ``sel.selected`` and extends ``sel.swaps``, ``sel.pruned`` and ``sel.passes``;
    ``tick``: each candidate on the way. Returns (final, the selection path)."""
    path = list(sel.selected)
    limit = max(plan.max_causes or len(causes), len(roots[0].causes))
    final, seen = None, set()
    for _ in range(plan.passes):
        found, forward = forward_search(problem, causes, [final] if final is not None else roots, base, limit,
                                        plan.beam, say, tick)
        if found is None:
            break
        path += forward if not path else forward[1:]
        if final is not None and found is final:
            break  # the pass added nothing
        final = found
        n_swaps, n_pruned = len(sel.swaps), len(sel.pruned)
        if plan.swap and not _within_noise(final):
            final, made = swap_refine(problem, causes, final, say, tick=tick)
            sel.swaps += made
        if plan.prune:
            final, made = prune_set(problem, final, say, tick=tick)
            sel.pruned += made
        if len(sel.swaps) > n_swaps or len(sel.pruned) > n_pruned:
            path.append(final)
        sel.passes.append({"stage": list(stage) if stage is not None else None, "causes": list(final.names),
                           "bic": final.bic, "held_out_error": final.cv_error})
        say(f"  pass {len(sel.passes)}: {' + '.join(final.names)}, χ²/dof {final.reduced_chi2:.2f}, "
            f"held out {final.cv_error:.4f}")
        key = frozenset(final.names)
        if _within_noise(final) or key in seen:
            break
        seen.add(key)
    return final, path


def _within_noise(f: Fit) -> bool:
    return within_noise(f.chi2, f.n - f.k)


def _root(sel: Selection, singles):
    """The single the verdict names: the root of the final set's path, or where a swap took its
    cause out, the single of the cause swapped in for it (swap by swap), or where the backward
    check dropped it, the strongest single among the final set's causes; None without a path."""
    root = sel.selected[0] if sel.selected else None
    by_name = {f.causes[0].name: f for f in singles}
    for sw in sel.swaps:
        if root is not None and sw["out"] == root.causes[0].name:
            root = by_name[sw["in"]]
    if root is not None and sel.final is not None and root.causes[0] not in sel.final.causes:
        root = min((f for f in singles if f.causes[0] in sel.final.causes), key=lambda f: f.bic)
    return root


def stage_names(plan: SearchPlan) -> list:
    """The stages of ``plan`` as the result's JSON lists them (each a list of cause names, the
    last the whole catalogue: null)."""
    return [list(s) for s in plan.stages] + [None] if plan.stages else []
