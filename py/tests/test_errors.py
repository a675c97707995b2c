"""The exception hierarchy and the panic guard."""

from __future__ import annotations

import numpy as np
import pytest

import goalgrasp
from goalgrasp import _goalgrasp


@pytest.mark.parametrize(
    "cls",
    [goalgrasp.CloudError, goalgrasp.FitError, goalgrasp.KinematicsError, goalgrasp.PlanningError],
)
def test_hierarchy(cls: type[Exception]) -> None:
    assert issubclass(cls, goalgrasp.GoalgraspError)
    assert issubclass(cls, ValueError)
    assert cls.__module__ == "goalgrasp"
    assert cls.__doc__


@pytest.mark.parametrize("detached", [False, True])
def test_a_rust_panic_becomes_goalgrasp_error(detached: bool) -> None:
    with pytest.raises(goalgrasp.GoalgraspError, match="internal error .*forced panic") as info:
        _goalgrasp._force_panic(detached=detached)
    assert type(info.value) is goalgrasp.GoalgraspError
    # the module still works afterwards
    r = goalgrasp.Robot.embedded()
    assert r.fk(np.zeros(7)).shape == (4, 4)


def test_errors_are_catchable_as_value_error() -> None:
    with pytest.raises(ValueError, match="empty point cloud"):
        goalgrasp.fit_superquadric(np.zeros((0, 3)))
