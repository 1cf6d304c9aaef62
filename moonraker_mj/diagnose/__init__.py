"""Measured data in, insight out: what the simulation gets wrong, the cause, the extension, the gain.

1. **Residuals.** Every measured condition is simulated with the current model (one-wheel rows
   through the wheel–soil model, traverse runs through the co-simulation); residuals are
   reported per output, binned by slip, slip angle, load, slope or time, and against the
   measurement noise (χ² per point).
2. **Causes.** A catalogue of candidate causes, each a named model extension or parameter change
   with bounds (:data:`CATALOGUE`), is fitted to the data by maximum likelihood on
   noise-normalised residuals (bounded least squares for one-wheel rows), and ranked by BIC (−2 ln L + k ln n), with grouped cross-validation
   (held-out slip angles, loads or runs) as the second opinion. −2 ln L is χ² for one-wheel rows
   (independent); a traverse's samples are not (its errors integrate), so there it is the
   likelihood of white measurement noise plus an AR(1) drift per run and channel, the noise
   fitted for each model (:meth:`TraverseProblem.noise_fit`). Decision rules:

   * no candidate improves BIC by 10 or more (strong evidence, Kass & Raftery): ``none``;
   * the best explains the data to within noise (χ² within 3σ of its distribution): that cause;
   * otherwise causes are added while each improves BIC by 10 and the held-out error (or, moving no
     force, keeps the force error and lowers the held-out χ²: :func:`selection.helps_held_out`) (greedily, or
     keeping the ``beam`` best cause sets of each size: :func:`selection.forward_search`); if even that leaves
     χ² beyond noise, the verdict is ``unexplained`` (outside the catalogue).
   After every fit, what the data cannot tell apart (:mod:`.confounding`): causes whose parameters
   trade off (|ρ| ≥ 0.9), a parameter with a flat profile, or a candidate that replaces the last
   cause within ΔBIC 6 are reported as ``confounded_with`` with the run that would separate them
   (:mod:`.separation`), and only the identifiable causes are ``named``. What the user knows
   (``known``) enters every fit as a prior (:mod:`.priors`).
3. **Extension.** The selected causes with their fitted values become a new parameter set
   (kind ``fitted``, with provenance) in the user folder, usable by name.
4. **Gain.** Error before and after, on the fitting data and held out (cross-validation): RMSE of
   forces over the load for one-wheel data, the thesis's side-slip / distance for traverses.

One module a job: :mod:`.catalogue` (the causes, what each changes, its domain), :mod:`.problems`
(one-wheel rows and traverses against the model: residuals and errors; the sinkage and force
splits, the static tests as data), :mod:`.noise` (white noise plus AR(1) drift), :mod:`.residuals`
(where they sit, by bin), :mod:`.fitting` (least squares, the traverse's likelihood, standard
errors), :mod:`.linearised` and :mod:`.traverse_screen` (candidates screened by Gauss–Newton steps:
one-wheel cause sets from their parent's Jacobian, a traverse's single causes from the base model),
:mod:`.selection` (BIC, cross-validation, the searches' steps), :mod:`.search` (the search a
diagnosis runs: its plan, stages and passes), :mod:`.start` (a previous diagnosis as the start),
:mod:`.confounding` (what the data cannot tell apart), :mod:`.priors` (what the user knows),
:mod:`.separation` (what would separate confounded causes), :mod:`.floor` and :mod:`.reference`
(what a held-out error can be expected to reach), :mod:`.record` and :mod:`.extension` (the fitted
sets, the gain), :mod:`.report`, :mod:`.plots` and :mod:`.summary` (what is written and printed),
and :mod:`.procedure` (:func:`diagnose`, the steps above in order).
"""

from .catalogue import CATALOGUE, DEG, PARAMS, RIG_LOAD_RANGE, WHEEL_AND_TEST_CAUSES, Cause, Param, apply_causes, \
    base_value, param_range, rig_of, sinkage_offset_of
from .confounding import DELTA_BIC_EQUIVALENT, RHO_CONFOUNDED, identifiability
from .extension import RIG_LAWS, RIG_UNITS, write_extension
from .fitting import FD_STEP_ONE_WHEEL, ROUGH_STEP_RATIO, ROUGH_TOLERANCE, Fit, fit_causes, rough_warning, \
    smoothness_check
from .floor import floor_pooled, floor_table_markdown, model_family_floor
from .problems import FAR_OFF, OneWheelProblem, TraverseProblem
from .problems.one_wheel import DATA_V_EPS_SHARE
from .problems.sinkage_split import BEARING_OK
from .problems.static_block import STATIC_LOAD_SHARES, STATIC_NODES, STATIC_SIGMA_FLOOR_M
from .problems.traverse import CHANNELS, PREDICTIONS_KEPT
from .priors import parse_known
from .procedure import diagnose
from .record import fit_domain
from .reference import INTERPOLATION_METHODS, interpolation_reference
from .report import write_report
from .residuals import locked_wheel, residual_reading
from .search import MAX_PASSES, ONE_WHEEL_PLAN, QUICK, TRAVERSE_PLAN, SearchPlan, search_plan
from .selection import DELTA_BIC_CONFOUNDED, DELTA_BIC_SIGNIFICANT, MAX_BEAM, PRUNE_ROUNDS, SCREEN_FITS, \
    SCREEN_REFIT_BIC, SWAP_ROUNDS, cross_validate, within_noise
from .separation import separating_measurement
from .start import start_set
from .summary import summary_lines

__all__ = [
    "BEARING_OK", "CATALOGUE", "CHANNELS", "DATA_V_EPS_SHARE", "DEG", "DELTA_BIC_CONFOUNDED", "DELTA_BIC_EQUIVALENT",
    "DELTA_BIC_SIGNIFICANT", "FAR_OFF", "FD_STEP_ONE_WHEEL", "INTERPOLATION_METHODS", "MAX_BEAM", "MAX_PASSES",
    "ONE_WHEEL_PLAN", "PARAMS", "PREDICTIONS_KEPT", "PRUNE_ROUNDS", "QUICK", "RHO_CONFOUNDED", "RIG_LAWS",
    "RIG_LOAD_RANGE", "RIG_UNITS", "ROUGH_STEP_RATIO", "ROUGH_TOLERANCE", "SCREEN_FITS",
    "SCREEN_REFIT_BIC", "STATIC_LOAD_SHARES", "STATIC_NODES", "STATIC_SIGMA_FLOOR_M", "SWAP_ROUNDS", "TRAVERSE_PLAN",
    "WHEEL_AND_TEST_CAUSES", "Cause", "Fit", "OneWheelProblem", "Param", "SearchPlan", "TraverseProblem",
    "apply_causes", "base_value", "cross_validate", "diagnose", "fit_causes", "fit_domain", "floor_pooled",
    "floor_table_markdown", "identifiability", "interpolation_reference", "locked_wheel", "model_family_floor",
    "param_range", "parse_known", "residual_reading", "rig_of", "rough_warning", "search_plan",
    "separating_measurement", "sinkage_offset_of", "smoothness_check", "start_set", "summary_lines", "within_noise",
    "write_extension", "write_report",
]
