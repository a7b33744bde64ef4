"""A planning task: every fact the planning side knows about one task, in one object.

A task is a subclass of :class:`PlanningTask` registered once (:func:`hammr.tasks.register`):
its name (the name the robot side, e.g. ``hammr.sim``, offers the task under), its kind
(:class:`~hammr.plan.Category`), the words that ask for it and how they are read, its
parameters (defaults, ranges in metres, edit aliases), its steps and their reasons, its risk
rule, the goal every edited plan must still reach, what perception is asked to find, and the
reference figures it is compared with, if any. The parser, the templates, the approval gate's
derivation and ``hammr tasks`` read these; nothing else lists tasks.

The planning side sees no robot: a task module imports no backend and no simulator.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Literal

from hammr.errors import InvalidInputError
from hammr.plan import Category, Parameter, Plan, Primitive, RiskLevel, Step

if TYPE_CHECKING:
    from hammr.language.reading import _Words
    from hammr.language.spec import TaskSpec

__all__ = ["ParameterSpec", "PlanningTask", "ReferenceFigures", "SequenceState", "raw_step"]


@dataclass(frozen=True)
class ParameterSpec:
    """Default and inclusive range of one parameter, in its unit, and the words an edit may use.

    Attributes:
        name: snake_case identifier (``"approach_height"``).
        default, min, max: in ``unit``.
        description: what the number means physically.
        aliases: phrases an edit request may name it by (``"hover height"``), besides its name.
        unit: ``"m"`` (a length, metres) or ``"m/s"`` (a speed, metres per second).
    """

    name: str
    default: float
    min: float
    max: float
    description: str
    aliases: tuple[str, ...] = ()
    unit: Literal["m", "m/s"] = "m"

    def make(self) -> Parameter:
        """The parameter at its default value."""
        return Parameter(
            name=self.name,
            value=self.default,
            unit=self.unit,
            min=self.min,
            max=self.max,
            default=self.default,
            description=self.description,
        )


@dataclass(frozen=True)
class ReferenceFigures:
    """A published result a task is shown beside (e.g. the HAMMR paper's Table 1 row)."""

    successes: int
    trials: int
    cause: str | None

    @property
    def rate(self) -> float:
        """Success rate in [0, 1]."""
        return self.successes / self.trials


@dataclass
class SequenceState:
    """What the sequence rule knows after each step of a plan (``hammr.templates.sequence``).

    Attributes:
        gripper: ``"open"``, ``"closed"`` or ``"unknown"``.
        holding: the phrase of the object held, or ``None``.
        pose: where the tool is: (``"free"`` | ``"above"`` | ``"grasp"`` | ``"placed"`` |
            ``"pressed"`` | ``"at"`` | ``"behind"`` (an object to push) | ``"pushed"`` (an
            object pushed to the phrase), the phrase it is at or ``None``).
        placed: unused by the built-in tasks (kept for tasks of one's own).
        delivered: objects released or pushed to their destination so far.
        pressed: whether a PRESS step ran.
    """

    gripper: str = "unknown"
    holding: str | None = None
    pose: tuple[str, str | None] = ("free", None)
    placed: int = 0
    delivered: int = 0
    pressed: bool = False


def raw_step(
    primitive: Primitive,
    target: str | None = None,
    parameters: tuple[str, ...] = (),
    level: int = 0,
) -> Step:
    """A step before numbering and justification (what :meth:`PlanningTask.steps` returns)."""
    return Step(
        index=1,
        primitive=primitive,
        target=target,
        parameters=parameters,
        justification="-",
        stack_level=level,
    )


class PlanningTask(ABC):
    """The planning side of one task. Subclass it, fill in the class attributes, implement the
    abstract methods and register an instance (:func:`hammr.tasks.register`).

    Words (read by the rule-based parser, ``hammr.language``):
        verbs: action words that may ask for this task ("reach", "touch").
        nouns: extra object nouns this task brings, word -> object kind (the shared nouns are
            ``hammr.language.vocabulary.NOUNS``).
        roles: word roles the task may leave unused besides determiners, courtesy words,
            conjunctions, adjectives and pronouns ("to", "of", "particle", ...).
        loose_kinds: object kinds a command may name without the task using them ("self":
            "with the gripper", "table").
        table_anywhere: whether a command may name the table anywhere ("on the table"); else
            only after "from" or "off" ("pick it up from the table").
        particles: particles that may complete its verbs ("up", "down").
        object_kinds: kinds of the object acted on.
        destination: the fixed destination phrase (``"bin"``), or ``None``.
        destination_kinds: kinds a command may call the fixed destination by.
        destination_colours: colours that may describe the fixed destination.
        destination_kind: the kind of the fixed destination's phrase (``"bin"``), or ``None``
            where it is read from the phrase.
        ignored_colours: colours an object's name may hold that do not choose it (the
            rubbish's "silver paper").
        colour: ``"required"`` (the object is chosen by colour), ``"optional"`` or ``"none"``.
        counts: how many objects one plan may act on (``(1,)``; a stack ``(2, 3, 4)``).
    """

    name: ClassVar[str]
    """The task's name, shared with the robot side (``"reach_target"``)."""
    category: ClassVar[Category]
    """The task's kind, held in its plans' JSON."""
    summary: ClassVar[str]
    """What it does with an example, for messages: "reach a coloured target sphere ('reach
    the red target')"."""
    examples: ClassVar[tuple[str, ...]] = ()
    """Commands it plans."""
    model_hint: ClassVar[str] = ""
    """What the kind means, for a language model choosing among the kinds ("press a coloured
    button"); empty: the summary."""
    destination_hint: ClassVar[str | None] = None
    """How a language model names the destination (``'"bin"'``); ``None``: the fixed
    destination quoted, or no destination."""
    parameters: ClassVar[tuple[ParameterSpec, ...]] = ()
    """Its adjustable parameters, in display order."""
    reference: ClassVar[ReferenceFigures | None] = None
    """A published result to show beside hammr's own, if any."""
    order: ClassVar[int] = 1000
    """Where it is listed (lower first; the built-in tasks take 10-60)."""
    description: ClassVar[str | None] = None
    """The task in a few words for a plan's rendering, a template of ``{object}`` (the plan's
    first object), ``{destination}`` and ``{count}`` ("press the {object}"); ``None``: the
    task overrides :meth:`describe`."""
    perceived: ClassVar[tuple[tuple[str, str], ...] | None] = None
    """What perception is asked to find, ``(phrase, role)`` pairs whose phrases are templates
    of a variation's parameters (``("{color} cube", "target")``; a parameter the variation
    lacks reads as empty); ``None``: the task overrides :meth:`asks`."""

    verbs: ClassVar[frozenset[str]] = frozenset()
    nouns: ClassVar[Mapping[str, str]] = {}
    roles: ClassVar[frozenset[str]] = frozenset()
    loose_kinds: ClassVar[frozenset[str]] = frozenset({"self", "table"})
    table_anywhere: ClassVar[bool] = False
    particles: ClassVar[frozenset[str]] = frozenset()
    object_kinds: ClassVar[frozenset[str]] = frozenset()
    destination: ClassVar[str | None] = None
    destination_kinds: ClassVar[frozenset[str]] = frozenset()
    destination_colours: ClassVar[frozenset[str]] = frozenset()
    destination_kind: ClassVar[str | None] = None
    ignored_colours: ClassVar[frozenset[str]] = frozenset()
    colour: ClassVar[Literal["required", "optional", "none"]] = "required"
    counts: ClassVar[tuple[int, ...]] = (1,)

    # ------------------------------------------------------------------ reading words
    @abstractmethod
    def claims(self, w: _Words) -> bool:
        """Whether the command's object phrases ask for this task (before its words are
        checked): the parser refuses a command that several tasks claim as ambiguous."""

    @abstractmethod
    def read(self, w: _Words) -> tuple[TaskSpec, set[int]]:
        """The task spec of a command this task claimed, and the token indices it used.

        Raises:
            PlanningError, CommandNotUnderstood: the command asks for this task in a way the
                task cannot do (say what to write instead).
        """

    def uses_word(self, w: _Words, i: int) -> bool:
        """Whether the token ``i``, which :meth:`read` left unused and the shared rules do not
        allow, is still fine for this task ("get rid of" for the rubbish). Default: no."""
        return False

    def count_error(self, count: int) -> str:
        """The refusal of a spec for ``count`` objects, which is not one of :attr:`counts`."""
        return f"A {self.category.value} task acts on one object, not {count}."

    def colourless_error(self) -> str:
        """The refusal of a spec that names a colour for a task whose object has none."""
        return f"The object of a {self.category.value} task has no colour; color must be None."

    def mentioned_kinds(self, spec: TaskSpec) -> tuple[str, ...]:
        """Object kinds, besides its object's and destination's, a command for ``spec`` may
        name ("target" for the reach sphere); a language model's reading must keep them."""
        return ()

    def canonical_destination(self, spec: TaskSpec) -> str | None:
        """The spec's destination in canonical form (the fixed one, checked against the
        words allowed for it). Override for a destination that is perceived.

        Raises:
            PlanningError: the destination is not this task's.
        """
        from hammr.language.spec import fixed_destination

        return fixed_destination(self, spec)

    # ---------------------------------------------------------------- the template
    @abstractmethod
    def steps(self, spec: TaskSpec) -> Sequence[Step]:
        """The task's steps for ``spec`` (made with :func:`raw_step`; numbered and justified
        by the templates)."""

    @abstractmethod
    def reason(
        self, spec: TaskSpec, step: Step, parameters: Mapping[str, Parameter], holding: bool
    ) -> str:
        """Why ``step`` is there, naming its parameters and their values (``holding``:
        whether an object is held before it)."""

    @abstractmethod
    def risk(self, spec: TaskSpec) -> tuple[RiskLevel, str]:
        """Risk from the task's structure alone (never the command's words), and why."""

    @abstractmethod
    def goal_problem(self, spec: TaskSpec, state: SequenceState) -> str | None:
        """What is missing for the task's goal after the last step, or ``None``."""

    def step_problem(self, spec: TaskSpec, state: SequenceState, step: Step) -> str | None:
        """A precondition of ``step`` of this task's own, beyond the shared sequence rule."""
        return None

    def describe(self, plan: Plan) -> str:
        """The task in a few words for the plan's rendering ("press the red button"): the
        :attr:`description` filled in from ``plan``."""
        if self.description is None:
            raise _undeclared(self, "description", "describe")
        return self.description.format(
            object=plan.objects[0], destination=plan.destination, count=plan.count
        )

    # ---------------------------------------------------------------- perception
    def asks(self, parameters: Mapping[str, object]) -> tuple[tuple[str, str], ...]:
        """What perception is asked to find for a variation's ``parameters`` (the robot's
        task parameters, e.g. ``{"color": "red"}``): ``(phrase, role)`` pairs, role one of
        ``target``, ``button``, ``zone``, ``rubbish``, ``bin``, ``plane``; by default
        :attr:`perceived` filled in from ``parameters``."""
        if self.perceived is None:
            raise _undeclared(self, "perceived", "asks")
        values = _Blank(parameters)
        return tuple((phrase.format_map(values), role) for phrase, role in self.perceived)

    # ---------------------------------------------------------------- derived
    def hint_for_model(self) -> str:
        """What the kind means, for a language model: :attr:`model_hint` or the summary."""
        return self.model_hint or self.summary

    def destination_for_model(self) -> str | None:
        """How a language model names the destination, or ``None`` for a task without one."""
        if self.destination_hint is not None:
            return self.destination_hint
        return None if self.destination is None else f'"{self.destination}"'

    def default_parameters(self) -> dict[str, Parameter]:
        """The task's parameters at their defaults, name -> Parameter."""
        return {spec.name: spec.make() for spec in self.parameters}

    def __repr__(self) -> str:
        return f"<task {self.name} ({self.category.value})>"


class _Blank(dict[str, object]):
    """A variation's parameters, an absent one reading as empty (``parameters.get(k, "")``)."""

    def __missing__(self, key: str) -> str:
        return ""


def check_declared(task: PlanningTask) -> None:
    """Refuse a task that neither sets :attr:`~PlanningTask.description` nor overrides
    ``describe``, or likewise ``perceived`` and ``asks``.

    Raises:
        InvalidInputError: naming the attribute to set.
    """
    for attribute, method in (("description", "describe"), ("perceived", "asks")):
        overridden = getattr(type(task), method) is not getattr(PlanningTask, method)
        if getattr(task, attribute) is None and not overridden:
            raise _undeclared(task, attribute, method)


def _undeclared(task: PlanningTask, attribute: str, method: str) -> InvalidInputError:
    return InvalidInputError(
        f"Task {task.name} declares no {attribute}; set the class attribute {attribute} or "
        f"override {method}()."
    )
