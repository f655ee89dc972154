"""The exceptions broth raises."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence


class BrothError(Exception):
    """A failure inside broth (the base class of broth's own exceptions)."""


@dataclass(frozen=True)
class Problem:
    """One problem with a scenario, as the command line reports it.

    ``str(problem)`` is the line ``broth validate`` prints for it:
    ``FILE:LINE:COLUMN: KEY: MESSAGE``.
    """

    #: What is wrong: ``"io"`` (the file cannot be read), ``"syntax"``
    #: (not TOML), ``"unknown_key"``, ``"wrong_type"``, ``"out_of_range"``
    #: or ``"invalid"`` (a rule between keys, a method or selector string).
    kind: str
    #: The file: its path as given, ``"<built-in>"``, or ``"--set"`` for
    #: the ``set=`` overrides.
    file: str
    #: 1-based line and column, when known.
    line: int | None
    column: int | None
    #: The dotted key (``"world.robots"``), or ``""`` for the whole file.
    key: str
    #: Everything after ``KEY:`` in the report.
    message: str
    #: What is allowed there, as a list, when it is one: the keys of the
    #: table (an unknown key) or the values of a key with fixed choices.
    allowed: tuple[str, ...] | None
    #: For a wrong type or a value out of range: what was expected, and
    #: what was found.
    expected: str | None
    got: str | None
    #: The report's line.
    text: str

    def __str__(self) -> str:
        return self.text


class ScenarioError(BrothError, ValueError):
    """A scenario (a file, the ``set=`` overrides, a sweep value) was refused.

    ``str(error)`` is exactly what the command line prints (one problem a
    line); ``problems`` holds each one, and ``file``, ``line``, ``column``,
    ``key`` and ``allowed`` are those of the first.
    """

    problems: tuple[Problem, ...]

    def __init__(self, message: str, problems: Sequence[Problem]) -> None:
        super().__init__(message)
        self.problems = tuple(problems)

    @property
    def file(self) -> str:
        return self.problems[0].file

    @property
    def line(self) -> int | None:
        return self.problems[0].line

    @property
    def column(self) -> int | None:
        return self.problems[0].column

    @property
    def key(self) -> str:
        return self.problems[0].key

    @property
    def allowed(self) -> tuple[str, ...] | None:
        return self.problems[0].allowed


class SweepError(BrothError):
    """A sweep was refused or failed, or a result folder cannot be read as asked.

    ``refused`` is True for bad input, where the command line exits with
    status 2 and nothing is run or changed: a folder that holds another
    plan, a single run or parts of other options; a folder ``scan`` cannot
    open (no manifest, runs missing or damaged, no such table). It is False
    for a sweep that failed while running (a part that cannot be written).
    """

    refused: bool

    def __init__(self, message: str, refused: bool) -> None:
        super().__init__(message)
        self.refused = refused


def _scenario_error(message: str, problems: Sequence[dict[str, Any]]) -> ScenarioError:
    """Builds the ScenarioError the compiled module raises."""
    return ScenarioError(
        message,
        [
            Problem(
                **{
                    **p,
                    "allowed": None if p["allowed"] is None else tuple(p["allowed"]),
                }
            )
            for p in problems
        ],
    )
