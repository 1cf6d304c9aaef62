"""The two problems a diagnosis solves: measured data against the model, as residuals in units of
the noise and as physical errors; one-wheel rows (:class:`OneWheelProblem`), traverses
(:class:`TraverseProblem`) or a summary table of runs (:class:`SummaryProblem`)."""

from ...measured import OneWheelDataset, SummaryDataset
from .common import FAR_OFF, dataset_options, options_for
from .one_wheel import OneWheelProblem
from .summary import SummaryProblem
from .traverse import TraverseProblem


def problem_for(data, options=None, workers=None):
    """The problem of a loaded dataset: one-wheel rows, traverses or a summary table (``workers``
    simulate those)."""
    if isinstance(data, OneWheelDataset):
        return OneWheelProblem(data, options)
    if isinstance(data, SummaryDataset):
        return SummaryProblem(data, options, workers=workers)
    return TraverseProblem(data, options, workers=workers)


__all__ = ["FAR_OFF", "OneWheelProblem", "SummaryProblem", "TraverseProblem", "dataset_options", "options_for",
           "problem_for"]
