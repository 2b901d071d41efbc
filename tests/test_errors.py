"""Errors cross process boundaries intact: a worker's bad-input error reaches the parent
(tests/bench/test_bench_eval.py runs one through `neurosym eval --workers 2`)."""

from __future__ import annotations

import pickle

from neurosym.errors import DomainError, GoalError, NeurosymError, SceneError, SourceError, Span


def test_every_error_survives_a_pickle_round_trip() -> None:
    span = Span(2, 3, 7)
    errors = [
        GoalError("goal.g", "on(a, b)\nleft(x,", span, "expected an argument"),
        DomainError(None, "(define", None, "unbalanced parentheses"),
        SceneError("scene.npz: no 'points' array."),
        NeurosymError("plain"),
    ]
    for error in errors:
        back = pickle.loads(pickle.dumps(error))
        assert type(back) is type(error) and str(back) == str(error)
        if isinstance(error, SourceError):
            assert (back.path, back.span, back.message) == (error.path, error.span, error.message)
