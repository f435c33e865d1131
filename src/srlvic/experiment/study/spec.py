"""Study files: a TOML declaration of many runs, validated and expanded before anything runs.

A study is one or more *experiments*. Each experiment is a grid: gait sources × parameter
variations × seeds × controllers. Every key of an experiment may also be given at the top level of
the file, where it is the default of every experiment; a file without ``[[experiment]]`` tables is
a single experiment named ``main``. See ``docs/studies.md`` for the format and examples.

Expansion turns every grid point into a :class:`RunSpec`: a fully resolved, validated
:class:`~srlvic.experiment.config.Config` (the defaults + the study's ``base`` + the experiment's ``base`` +
the source's ``[gait]`` keys + the grid point + duration, seed and one controller), identified by
a stable hash of that configuration (:func:`config_hash`). Everything a user can get wrong (an
unknown key, a wrong type, an empty list, a value a ``Config`` refuses, a gait file that does not
exist) raises a one-line :class:`~srlvic.errors.ConfigError` naming the key before any run starts.
"""

from __future__ import annotations

import glob as globmod
import hashlib
import itertools
import json
import math
import os
import re
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

from pydantic import Field, ValidationError, field_validator, model_validator

from srlvic.control.hybrid import CONTROLLER_KINDS
from srlvic.errors import ConfigError, read_text_file
from srlvic.experiment.config import Config, config_from_dict, merge_dicts
from srlvic.gait.config import GaitConfig
from srlvic.parameters import Params, one_line

HASH_LENGTH = 16
"""Hex digits of a run's hash."""
SHARED_GAIT_ENV = "SRLVIC_SHARED_GAIT"
"""Environment variable that sets ``${SHARED_GAIT}`` (before the study file's ``shared_gait``)."""
PATH_KEYS = ("gait.file", "gait.events_file", "gait.calibration")
"""Configuration keys holding file paths: placeholders expanded, relative paths taken from the
study file's folder, existence checked, and hashed by content."""
OPTIONAL_PATH_KEYS = ("controller.network",)
"""Keys that may hold a path (made absolute when it names a file beside the study) or a name."""
RESERVED_KEYS = {
    "simulation.controllers": "controllers",
    "simulation.seed": "seeds",
    "simulation.duration": "duration",
    "gait.file": "sources",
}
"""Configuration keys a grid may not vary: the study has its own keys for them."""
SPEED_KEY = "gait.speed_m_s"
"""Variation key of a source's ``speeds``."""

_PLACEHOLDER = re.compile(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}")
_NAME = r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$"


def _nonempty(v: Any) -> Any:
    if v is not None and len(v) == 0:
        raise ValueError("empty list: the study would have no runs")
    return v


class SourceSpec(GaitConfig):
    """A gait source: the ``[gait]`` keys of the runs (any of them), plus how to name and sweep it.

    No ``file`` and no ``glob``: the bundled normative gait.
    """

    name: str | None = Field(None, pattern=_NAME)
    """Subject label (default: the file's stem, ``normative`` for the normative gait)."""
    glob: str | None = None
    """A file pattern (``*``, ``?``, ``[...]``, ``{a,b}``): one source per matching file, named by
    its stem."""
    speeds: tuple[float, ...] | None = None
    """Walking speeds [m/s] to sweep (``gait.speed_m_s``; for a file also
    ``use_file_speed = false``)."""

    @field_validator("speeds")
    @classmethod
    def _speeds(cls, v: tuple[float, ...] | None) -> tuple[float, ...] | None:
        return _nonempty(v)

    @model_validator(mode="after")
    def _one_origin(self) -> SourceSpec:
        if self.file is not None and self.glob is not None:
            raise ValueError("give either file or glob, not both")
        if self.glob is not None and self.name is not None:
            raise ValueError("a glob source is named by its files; leave out name")
        return self

    def gait_overrides(self) -> dict[str, Any]:
        """The ``[gait]`` keys this source sets (JSON-ready)."""
        d = self.model_dump(mode="json", exclude_unset=True)
        for k in ("name", "glob", "speeds", "file"):
            d.pop(k, None)
        return d


class ExperimentFields(Params):
    """The keys an experiment sets (each defaults to the study's top-level value)."""

    sources: tuple[SourceSpec, ...] | None = None
    """Gait sources (subjects)."""
    controllers: tuple[str, ...] | None = None
    """Controllers, any of ``iic_low``, ``iic_high``, ``vic`` (default: all three)."""
    seeds: tuple[int, ...] | None = None
    """Values of ``simulation.seed`` (default ``[0]``)."""
    duration: float | None = Field(None, gt=0.0, le=3600.0)
    """Trial length ``simulation.duration`` [s] (default: the configuration's)."""
    base: dict[str, Any] | None = None
    """Configuration overrides of every run (like a ``--config`` TOML file; dotted keys allowed).
    An experiment's ``base`` is merged over the study's."""
    grid: dict[str, Any] | None = None
    """Parameter variations, crossed: dotted configuration key → list of values."""
    points: tuple[dict[str, Any], ...] | None = None
    """Parameter variations, listed: each a table of dotted keys → value (crossed with ``grid``)."""

    @field_validator("sources", "controllers", "seeds", "points")
    @classmethod
    def _lists(cls, v: Any) -> Any:
        return _nonempty(v)

    @field_validator("controllers")
    @classmethod
    def _known(cls, v: tuple[str, ...] | None) -> tuple[str, ...] | None:
        if v is None:
            return v
        for k in v:
            if k not in CONTROLLER_KINDS:
                raise ValueError(
                    f"unknown controller {k!r} (expected one of {', '.join(CONTROLLER_KINDS)})"
                )
        if len(set(v)) != len(v):
            raise ValueError("a controller repeats")
        return v

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: tuple[int, ...] | None) -> tuple[int, ...] | None:
        if v is not None:
            if any(s < 0 for s in v):
                raise ValueError("seeds must be >= 0")
            if len(set(v)) != len(v):
                raise ValueError("a seed repeats")
        return v


class ExperimentSpec(ExperimentFields):
    """One ``[[experiment]]`` table."""

    name: str = Field(pattern=_NAME)
    """Name of the experiment (a column of the results table)."""


class StudySpec(ExperimentFields):
    """The study file."""

    name: str = Field(pattern=_NAME)
    """Name of the study (the default output folder is ``srlvic-studies/<name>``)."""
    description: str = ""
    """Free text, copied into the report."""
    shared_gait: Path | None = None
    """Value of ``${SHARED_GAIT}`` in paths (relative: to the study file's folder), unless the
    environment variable ``SRLVIC_SHARED_GAIT`` is set."""
    experiment: tuple[ExperimentSpec, ...] = ()
    """Experiments; without any, the top level is the single experiment ``main``."""

    @model_validator(mode="after")
    def _unique(self) -> StudySpec:
        names = [e.name for e in self.experiment]
        for n in names:
            if names.count(n) > 1:
                raise ValueError(f"experiment name {n!r} repeats")
        return self


# ---------------------------------------------------------------------------------------------
# Resolved runs


@dataclass(frozen=True)
class RunSpec:
    """One run: one controller on one scenario, fully resolved."""

    hash: str
    """Stable identifier: :func:`config_hash` of ``config``."""
    config: dict[str, Any]
    """The resolved configuration (``Config.to_dict()``), with ``simulation.controllers`` of one
    controller."""

    def payload(self) -> dict[str, Any]:
        """What a worker needs (plain data, picklable and JSON-ready)."""
        return {"hash": self.hash, "config": self.config}


@dataclass(frozen=True)
class Row:
    """One row of the study table: an experiment's grid point and the run that serves it."""

    experiment: str
    subject: str
    source: str
    controller: str
    seed: int
    duration_s: float
    variation: dict[str, Any]
    """Value of each varied configuration key (dotted) at this point."""
    run: RunSpec


@dataclass
class Experiment:
    """An experiment as resolved: its name, varied keys, subjects and controllers."""

    name: str
    variation_keys: list[str]
    subjects: list[str]
    controllers: list[str]


@dataclass
class StudyPlan:
    """Every run of a study, in order, with the rows of the table they fill."""

    spec: StudySpec
    path: Path | None
    """The study file (``None``: built from a dictionary)."""
    text: str | None
    """The study file's text, copied into the output folder."""
    experiments: list[Experiment]
    rows: list[Row]
    runs: dict[str, RunSpec] = field(default_factory=dict)
    """Unique runs by hash (rows of different experiments may share a run)."""

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def variation_keys(self) -> list[str]:
        """Every varied key, in order of first appearance."""
        keys: list[str] = []
        for e in self.experiments:
            keys += [k for k in e.variation_keys if k not in keys]
        return keys


# ---------------------------------------------------------------------------------------------
# Helpers


def canonical_json(obj: Any) -> str:
    """Canonical JSON text: sorted keys, no spaces, ASCII."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


_digests: dict[tuple[str, int, int], str] = {}


def file_digest(path: str | Path) -> str:
    """SHA-256 of a file's content (cached by path, size and modification time)."""
    p = Path(path)
    st = p.stat()
    key = (str(p.resolve()), st.st_size, st.st_mtime_ns)
    if key not in _digests:
        h = hashlib.sha256()
        with p.open("rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
        _digests[key] = h.hexdigest()
    return _digests[key]


def config_hash(config: dict[str, Any]) -> str:
    """Stable hash of a resolved configuration: SHA-256 of its canonical JSON, truncated.

    Files enter by their content, not their path (``{"sha256": ...}`` in place of the path), so a
    study keeps its hashes when its data folder moves (another machine, a cluster node).
    """
    data = json.loads(json.dumps(config))
    for key in (*PATH_KEYS, *OPTIONAL_PATH_KEYS):
        section, name = key.split(".")
        value = data.get(section, {}).get(name)
        if isinstance(value, str) and Path(value).is_file():
            data[section][name] = {"sha256": file_digest(value)}
    return hashlib.sha256(canonical_json(data).encode()).hexdigest()[:HASH_LENGTH]


merge = merge_dicts
"""Deep merge of nested dictionaries (``extra`` wins; the inputs are not changed)."""


def unflatten(flat: dict[str, Any]) -> dict[str, Any]:
    """``{"a.b": 1}`` → ``{"a": {"b": 1}}`` (nested values merged)."""
    out: dict[str, Any] = {}
    for key, value in flat.items():
        parts = key.split(".")
        nested: Any = value
        for p in reversed(parts):
            nested = {p: nested}
        out = merge(out, nested)
    return out


def flatten_leaves(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested tables → dotted keys of their non-table values."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            out.update(flatten_leaves(v, key))
        else:
            out[key] = v
    return out


def _unwrap(annotation: Any) -> Any:
    """The Params class inside ``X | None`` (or the annotation itself)."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return annotation


def check_key(dotted: str) -> None:
    """Raise ``ValueError`` unless ``dotted`` names a configuration key (``section.key...``)."""
    cls: Any = Config
    walked: list[str] = []
    for part in dotted.split("."):
        if not (isinstance(cls, type) and issubclass(cls, Params)):
            return  # inside a free-form value (a dict or list): the Config validates it
        if part not in cls.model_fields:
            where = ".".join(walked) or "the configuration"
            raise ValueError(f"{dotted}: unknown key ({where} has: {', '.join(cls.model_fields)})")
        walked.append(part)
        cls = _unwrap(cls.model_fields[part].annotation)
    if dotted in RESERVED_KEYS:
        raise ValueError(f"{dotted}: set by the study's {RESERVED_KEYS[dotted]!r} key, not a grid")


def _display(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, str):
        return value
    return canonical_json(value)


# ---------------------------------------------------------------------------------------------
# Loading and expansion


class _Resolver:
    """Expands placeholders and resolves relative paths of one study."""

    def __init__(self, spec: StudySpec, folder: Path) -> None:
        self.folder = folder
        env = os.environ.get(SHARED_GAIT_ENV)
        if env:
            self.shared: Path | None = Path(env)
        elif spec.shared_gait is not None:
            self.shared = self._absolute(Path(spec.shared_gait))
        else:
            self.shared = None

    def _absolute(self, p: Path) -> Path:
        p = p.expanduser()
        return p if p.is_absolute() else (self.folder / p)

    def expand(self, text: str, where: str) -> str:
        def sub(m: re.Match[str]) -> str:
            var = m.group(1)
            if var == "SHARED_GAIT":
                if self.shared is None:
                    raise ConfigError(
                        f"{where} = {text!r}: ${{SHARED_GAIT}} is not set (give shared_gait in "
                        f"the study file or set ${SHARED_GAIT_ENV})"
                    )
                return str(self.shared)
            if var not in os.environ:
                raise ConfigError(f"{where} = {text!r}: environment variable {var} is not set")
            return os.environ[var]

        return _PLACEHOLDER.sub(sub, text)

    def path(self, text: str, where: str) -> Path:
        """An existing file's absolute path; a one-line error naming ``where`` otherwise."""
        p = self._absolute(Path(self.expand(text, where)))
        if not p.exists():
            raise ConfigError(f"{where} = {text!r}: {p} does not exist")
        if not p.is_file():
            raise ConfigError(f"{where} = {text!r}: {p} is not a file")
        return p.resolve()

    def glob(self, pattern: str, where: str) -> list[Path]:
        expanded = self.expand(pattern, where)
        patterns = _braces(expanded)
        found: set[str] = set()
        for pat in patterns:
            full = str(self._absolute(Path(pat)))
            found.update(f for f in globmod.glob(full) if Path(f).is_file())
        if not found:
            raise ConfigError(f"{where} = {pattern!r}: matches no file")
        return [Path(f).resolve() for f in sorted(found)]

    def label(self, p: Path) -> str:
        """A machine-independent name of a data file: relative to ``${SHARED_GAIT}`` or the
        study folder when inside them, else its file name."""
        for root in (self.shared, self.folder):
            if root is None:
                continue
            try:
                return p.relative_to(Path(root).resolve()).as_posix()
            except ValueError:
                continue
        return p.name


def _braces(pattern: str) -> list[str]:
    """Expand ``{a,b}`` alternatives (shell-style brace expansion, not nested)."""
    m = re.search(r"\{([^{}]*,[^{}]*)\}", pattern)
    if not m:
        return [pattern]
    out: list[str] = []
    for alt in m.group(1).split(","):
        out += _braces(pattern[: m.start()] + alt + pattern[m.end() :])
    return out


def _grid_points(
    grid: dict[str, Any] | None, points: tuple[dict[str, Any], ...] | None, where: str
) -> tuple[list[str], list[dict[str, Any]]]:
    """Variation keys and the variation points (dotted key → value) of a grid and a list."""
    keys: list[str] = []
    axes: list[list[Any]] = []
    for key, values in flatten_leaves(grid or {}).items():
        if not isinstance(values, list):
            raise ConfigError(f"{where}grid.{key} = {values!r}: expected a list of values")
        if not values:
            raise ConfigError(f"{where}grid.{key}: empty list: the study would have no runs")
        try:
            check_key(key)
        except ValueError as exc:
            raise ConfigError(f"{where}grid.{exc}") from None
        keys.append(key)
        axes.append(values)
    listed: list[dict[str, Any]] = [{}]
    if points is not None:
        listed = []
        for i, pt in enumerate(points):
            flat = flatten_leaves(pt)
            if not flat:
                raise ConfigError(f"{where}points.{i}: empty table")
            for key in flat:
                try:
                    check_key(key)
                except ValueError as exc:
                    raise ConfigError(f"{where}points.{i}.{exc}") from None
                if key in keys:
                    raise ConfigError(f"{where}points.{i}.{key}: also varied by the grid")
            listed.append(flat)
    point_keys: list[str] = []
    for pt in listed:
        point_keys += [k for k in pt if k not in point_keys]
    out = []
    for combo in itertools.product(*axes):
        for pt in listed:
            out.append({**dict(zip(keys, combo, strict=True)), **pt})
    return keys + point_keys, out


def _resolve_paths(data: dict[str, Any], res: _Resolver, where: str) -> dict[str, Any]:
    data = json.loads(json.dumps(data))  # a deep copy
    for key in PATH_KEYS:
        section, name = key.split(".")
        value = data.get(section, {}).get(name)
        if value is not None:
            data[section][name] = str(res.path(str(value), f"{where}{key}"))
    for key in OPTIONAL_PATH_KEYS:
        section, name = key.split(".")
        value = data.get(section, {}).get(name)
        if isinstance(value, str):
            p = res._absolute(Path(res.expand(value, f"{where}{key}")))
            if p.is_file():
                data[section][name] = str(p.resolve())
    return data


def _base(raw: dict[str, Any] | None, where: str) -> dict[str, Any]:
    """A ``base`` table as nested overrides (dotted keys allowed), every key checked."""
    flat = flatten_leaves(raw or {})
    for key in flat:
        try:
            check_key(key)
        except ValueError as exc:
            raise ConfigError(f"{where}base.{exc}") from None
    return unflatten(flat)


def load_study(path: str | Path) -> StudyPlan:
    """Read, validate and expand a study file (a one-line :class:`ConfigError` if it is not valid)."""
    p = Path(path)
    text = read_text_file(p, ConfigError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML ({exc})") from None
    try:
        return study_from_dict(data, folder=p.resolve().parent, path=p, text=text)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None


def study_from_dict(
    data: dict[str, Any],
    folder: str | Path = ".",
    path: Path | None = None,
    text: str | None = None,
) -> StudyPlan:
    """Validate and expand a study given as a dictionary (relative paths from ``folder``)."""
    spec = _validate_study(data)
    res = _Resolver(spec, Path(folder).resolve())
    defaults = Config().to_dict()
    study_base = _base(spec.base, "")
    plan = StudyPlan(spec=spec, path=path, text=text, experiments=[], rows=[])
    for ei, ex in enumerate(spec.experiment or (ExperimentSpec(name="main"),)):
        _add_experiment(plan, ex, ei, res, defaults, study_base)
    return plan


class _Subject(NamedTuple):
    """A gait source as expanded: one subject of an experiment."""

    name: str
    source: str
    """Machine-independent label of the data (:meth:`_Resolver.label`, or ``normative``)."""
    gait: dict[str, Any]
    """The ``[gait]`` keys of its runs (with ``file`` for a recording)."""
    speeds: tuple[float, ...] | None


@dataclass(frozen=True)
class _Runs:
    """What every run of one experiment shares."""

    experiment: str
    label: str
    """Prefix of the experiment's error messages (empty for a single experiment)."""
    res: _Resolver
    defaults: dict[str, Any]
    base: dict[str, Any]
    controllers: list[str]
    seeds: list[int]
    duration: float | None


def _validate_study(data: dict[str, Any]) -> StudySpec:
    """The study's declaration, validated (a one-line :class:`ConfigError` otherwise)."""
    try:
        return StudySpec.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(one_line(exc)) from None


def _pick(spec: StudySpec, ex: ExperimentSpec, name: str) -> Any:
    """An experiment's key, or the study's top-level value when the experiment leaves it out."""
    v = getattr(ex, name)
    return v if v is not None else getattr(spec, name)


def _add_experiment(
    plan: StudyPlan,
    ex: ExperimentSpec,
    ei: int,
    res: _Resolver,
    defaults: dict[str, Any],
    study_base: dict[str, Any],
) -> None:
    """Append experiment ``ei`` to ``plan``: its description, then its rows and runs."""
    spec = plan.spec
    where = f"experiment.{ei}." if spec.experiment else ""
    label = f"experiment {ex.name!r}: " if spec.experiment else ""
    sources = _pick(spec, ex, "sources")
    if sources is None:
        raise ConfigError(f"{label}no sources (give [[sources]] or [[experiment.sources]])")
    runs = _Runs(
        experiment=ex.name,
        label=label,
        res=res,
        defaults=defaults,
        base=merge(study_base, _base(ex.base, where)),
        controllers=list(_pick(spec, ex, "controllers") or CONTROLLER_KINDS),
        seeds=list(_pick(spec, ex, "seeds") or (0,)),
        duration=_pick(spec, ex, "duration"),
    )
    grid_where = where if (ex.grid is not None or ex.points is not None) else ""
    keys, points = _grid_points(_pick(spec, ex, "grid"), _pick(spec, ex, "points"), grid_where)
    subjects = _expand_sources(sources, where if ex.sources is not None else "", res)
    names = _subject_names(subjects, label)
    keys = _with_speed_key(subjects, keys, label)
    plan.experiments.append(Experiment(ex.name, keys, names, runs.controllers))
    for subject in subjects:
        for speed in subject.speeds if subject.speeds is not None else (None,):
            for point in points:
                _add_point(plan, runs, subject, speed, point)


def _expand_sources(sources: tuple[SourceSpec, ...], where: str, res: _Resolver) -> list[_Subject]:
    """The subjects of an experiment's sources, in order (a glob gives one per matching file)."""
    subjects: list[_Subject] = []
    for si, src in enumerate(sources):
        subjects += _expand_source(src, f"{where}sources.{si}.", res)
    return subjects


def _expand_source(src: SourceSpec, where: str, res: _Resolver) -> list[_Subject]:
    """The subjects of one source: the files of a glob, one file, or the normative gait."""
    gait = src.gait_overrides()
    if src.glob is not None:
        return [
            _Subject(f.stem, res.label(f), {**gait, "file": str(f)}, src.speeds)
            for f in res.glob(src.glob, f"{where}glob")
        ]
    if src.file is not None:
        f = res.path(str(src.file), f"{where}file")
        return [_Subject(src.name or f.stem, res.label(f), {**gait, "file": str(f)}, src.speeds)]
    return [_Subject(src.name or "normative", "normative", gait, src.speeds)]


def _subject_names(subjects: list[_Subject], label: str) -> list[str]:
    """The subjects' names (a one-line error when two sources give the same name)."""
    names = [s.name for s in subjects]
    for n in names:
        if names.count(n) > 1:
            raise ConfigError(
                f"{label}subject {n!r} appears twice among the sources (name them apart)"
            )
    return names


def _with_speed_key(subjects: list[_Subject], keys: list[str], label: str) -> list[str]:
    """The variation keys, led by ``gait.speed_m_s`` when a source sweeps speeds."""
    if not any(s.speeds is not None for s in subjects):
        return keys
    if SPEED_KEY in keys:
        raise ConfigError(f"{label}{SPEED_KEY} is both a grid key and a source's speeds")
    return [SPEED_KEY, *keys]


def _add_point(
    plan: StudyPlan,
    runs: _Runs,
    subject: _Subject,
    speed: float | None,
    point: dict[str, Any],
) -> None:
    """Append the rows of one subject at one speed and grid point: one per seed and controller."""
    variation, over = _variation(subject, speed, point)
    where = f"{runs.label}{variation_label({'subject': subject.name, **variation})}: "
    merged = merge(merge(runs.base, over), unflatten(point))
    merged = _resolve_paths(merged, runs.res, where)
    for seed in runs.seeds:
        for kind in runs.controllers:
            cfg = _run_config(runs, merged, seed, kind, where)
            cfg_dict = cfg.to_dict()
            h = config_hash(cfg_dict)
            run = plan.runs.setdefault(h, RunSpec(hash=h, config=cfg_dict))
            plan.rows.append(
                Row(
                    experiment=runs.experiment,
                    subject=subject.name,
                    source=subject.source,
                    controller=kind,
                    seed=seed,
                    duration_s=cfg.simulation.duration,
                    variation=variation,
                    run=run,
                )
            )


def _variation(
    subject: _Subject, speed: float | None, point: dict[str, Any]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The varied keys of a grid point at a speed, and the ``[gait]`` overrides of its runs."""
    variation = dict(point)
    over = {"gait": dict(subject.gait)}
    if speed is not None:
        variation = {SPEED_KEY: speed, **variation}
        over["gait"]["speed_m_s"] = speed
        if "file" in subject.gait:
            over["gait"]["use_file_speed"] = False
    return variation, over


def _run_config(runs: _Runs, merged: dict[str, Any], seed: int, kind: str, where: str) -> Config:
    """The validated configuration of one run: defaults, the point's overrides, seed, controller."""
    sim: dict[str, Any] = {"controllers": [kind], "seed": seed}
    if runs.duration is not None:
        sim["duration"] = runs.duration
    full = merge(merge(runs.defaults, merged), {"simulation": sim})
    return config_from_dict(full, where.removesuffix(": "))


def variation_label(variation: dict[str, Any]) -> str:
    """``key=value, ...`` of a variation point (``baseline`` when nothing is varied)."""
    if not variation:
        return "baseline"
    return ", ".join(f"{k}={_display(v)}" for k, v in variation.items())


def is_number(v: Any) -> bool:
    """A real number (not a bool)."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(float(v))


__all__ = [
    "HASH_LENGTH",
    "Experiment",
    "ExperimentSpec",
    "Row",
    "RunSpec",
    "SourceSpec",
    "StudyPlan",
    "StudySpec",
    "canonical_json",
    "config_hash",
    "file_digest",
    "is_number",
    "load_study",
    "study_from_dict",
    "variation_label",
]
