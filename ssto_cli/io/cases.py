"""Reading a case file: YAML text -> checked :class:`CaseConfig` -> SI :class:`Case`.

The file is read as UTF-8 text and kept verbatim with its SHA-256, so a result file can carry
exactly the case that produced it. YAML is parsed with PyYAML's safe loader (no Python object
tags); the one addition is that a key given twice in the same mapping is an error, since the
plain loader silently keeps the last one (a limit stated twice would then be half-ignored).

Every problem is raised as :class:`CaseError`, whose message names the file, the dotted field
(``constraints.heating.limit``) and what was expected, one line per problem.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from ssto_cli.io.schema import CaseConfig, CaseFieldError, validation_problems
from ssto_cli.model.case import Case

__all__ = [
    "MAX_YAML_BYTES",
    "MAX_YAML_VALUES",
    "CaseError",
    "LoadedCase",
    "load_case",
    "load_yaml",
    "parse_case_text",
    "read_yaml_file",
    "read_yaml_mapping",
]


class CaseError(Exception):
    """A case (or a file it refers to) that cannot be used, with every problem named.

    Parameters
    ----------
    path
        The file with the problems.
    problems
        ``(field, message)`` pairs; ``field`` is a dotted path, or ``""`` for the file as a
        whole.
    """

    def __init__(self, path: Path | str, problems: list[tuple[str, str]]) -> None:
        self.path = Path(path)
        self.problems = problems
        super().__init__(self.__str__())

    def __str__(self) -> str:
        lines = []
        for field, message in self.problems or [("", "is not a usable case")]:
            where = f"{self.path}: {field}" if field else f"{self.path}"
            lines.append(f"{where}: {message}")
        return "\n".join(lines)


@dataclass(frozen=True)
class LoadedCase:
    """A case file as read: its text, hash, checked configuration and SI form.

    Parameters
    ----------
    path
        The case file.
    text
        The file's text, verbatim.
    sha256
        Hex SHA-256 of the file's bytes.
    config
        The checked configuration (dimensional values already in SI).
    case
        The domain form used by the solvers.
    """

    path: Path
    text: str
    sha256: str
    config: CaseConfig
    case: Case

    @property
    def name(self) -> str:
        """The case's name (its ``name`` key, or the file's stem)."""
        return self.case.name

    @property
    def digest(self) -> str:
        """``sha256:<hex>`` of the resolved case with its defaults (:func:`case_digest`)."""
        from ssto_cli.io.digest import case_digest

        return case_digest(self.config, self.path)

    @property
    def vehicle_digest(self) -> str:
        """``sha256:<hex>`` of the checked vehicle (:func:`vehicle_digest`)."""
        from ssto_cli.io.digest import vehicle_digest

        return vehicle_digest(self.config.vehicle, self.path)


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key repeated within one mapping."""


_FastLoader: Any = None
if getattr(yaml, "__with_libyaml__", False):

    class _CUniqueKeyLoader(yaml.CSafeLoader):
        """:class:`_UniqueKeyLoader` on libyaml's parser (PyYAML's ``CSafeLoader``)."""

    _FastLoader = _CUniqueKeyLoader


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> Any:
    loader.flatten_mapping(node)
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError:
            continue
        if key in seen:
            raise yaml.constructor.ConstructorError(
                "while reading a mapping", node.start_mark,
                f"the key {key!r} appears twice (first on line {seen[key] + 1}); expected each "
                "key once per mapping",
                key_node.start_mark,
            )
        seen[key] = key_node.start_mark.line
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


for _loader in (_UniqueKeyLoader, _FastLoader):
    if _loader is not None:
        _loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                _construct_mapping)


def load_yaml(text: str, *, unique_keys: bool = True) -> Any:
    """Parse YAML text with PyYAML's safe loader, on libyaml's parser where PyYAML has it.

    The same tags and the same values as ``yaml.safe_load``; libyaml's parser takes about a
    tenth of the pure-Python one's time (docs/benchmarks.md). A text with a character the
    pure-Python reader refuses goes to that loader directly, and a text libyaml refuses (or
    cannot encode: a lone surrogate of a damaged result file's case) is parsed again by it,
    so that every error raised, and its message (line, column, problem), is that loader's.
    With ``unique_keys`` a key repeated within one mapping is an error
    (:class:`_UniqueKeyLoader`); without, the last one is kept, as ``yaml.safe_load`` does.

    Raises
    ------
    yaml.YAMLError
        From the pure-Python loader.
    """
    slow: Any = _UniqueKeyLoader if unique_keys else yaml.SafeLoader
    fast: Any = _FastLoader if unique_keys else getattr(yaml, "CSafeLoader", None)
    if fast is not None and not yaml.reader.Reader.NON_PRINTABLE.search(text):
        try:
            return yaml.load(text, Loader=fast)  # noqa: S506 - a SafeLoader subclass
        except (yaml.YAMLError, ValueError, TypeError):
            pass  # parsed again below (text libyaml cannot take, such as lone surrogates)
    return yaml.load(text, Loader=slow)  # noqa: S506 - a SafeLoader subclass


def _read_text(path: Path, what: str = "a case file") -> tuple[str, str]:
    """Return the text and SHA-256 of ``path``, or raise :class:`CaseError`."""
    if not path.exists():
        raise CaseError(path, [("", f"no such file; expected {what} (YAML)")])
    if path.is_dir():
        raise CaseError(path, [("", f"is a directory; expected {what} (YAML)")])
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CaseError(path, [("", f"cannot be read ({exc.strerror or exc})")]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CaseError(
            path, [("", f"is not UTF-8 text (byte {exc.start}); expected {what} (YAML)")]
        ) from None
    return text, hashlib.sha256(raw).hexdigest()


def read_yaml_file(path: Path | str, what: str = "a case file") -> tuple[dict[str, Any], str, str]:
    """Read a YAML file of this tool (a case or sweep file): mapping, text and SHA-256.

    The one reader of both, with the same guards (:func:`read_yaml_mapping`: size, aliases,
    repeated keys, a mapping at the top).

    Raises
    ------
    CaseError
        Naming the file: missing, a directory, unreadable, not UTF-8, or not such YAML.
    """
    path = Path(path)
    text, sha256 = _read_text(path, what)
    return read_yaml_mapping(text, path), text, sha256


def _yaml_message(exc: yaml.MarkedYAMLError) -> str:
    """Describe a YAML error by line and column (1-based), with its context."""

    def at(mark: Any) -> str:
        return f"line {mark.line + 1}, column {mark.column + 1}"

    mark = exc.problem_mark or exc.context_mark
    problem = exc.problem or exc.context or "invalid YAML"
    lead = "YAML error" if isinstance(exc, yaml.constructor.ConstructorError) else (
        "YAML does not parse"
    )
    text = f"{lead} at {at(mark)}: {problem}" if mark else f"{lead}: {problem}"
    if exc.context and exc.context_mark is not None and exc.problem_mark is not None and (
        exc.context_mark.line != exc.problem_mark.line
    ):
        text += f" ({exc.context} started at {at(exc.context_mark)})"
    return text


MAX_YAML_VALUES = 100_000
"""Most values (mappings, lists and scalars, each alias counted as the values it stands for) a
YAML document of this tool may hold. The paper's case has about 100; a document of a few
hundred bytes whose aliases nest ("billion laughs") would otherwise expand to millions of
values in validation, copies and messages."""

MAX_YAML_BYTES = 1_000_000
"""Largest YAML text read (the paper's case file is about 2 KB)."""


def _expanded_size(data: Any, limit: int) -> int:
    """Values in ``data``, a shared (aliased) part counted each time it appears.

    Counting stops past ``limit``; linear in the distinct parts (a memo per object).
    """
    sizes: dict[int, int] = {}

    def size(node: Any) -> int:
        if not isinstance(node, dict | list):
            return 1
        key = id(node)
        if key in sizes:
            return sizes[key]
        sizes[key] = limit + 1  # a cycle (a recursive alias) is too large
        total = 1
        for item in (node.items() if isinstance(node, dict) else enumerate(node)):
            total += size(item[1]) + (size(item[0]) if isinstance(node, dict) else 0)
            if total > limit:
                break
        sizes[key] = min(total, limit + 1)
        return sizes[key]

    return size(data)


def read_yaml_mapping(text: str, path: Path | str) -> dict[str, Any]:
    """Parse YAML text whose top level must be a mapping.

    Parameters
    ----------
    text
        The YAML text.
    path
        The file it came from, for messages.

    Returns
    -------
    dict
        The parsed mapping.

    Raises
    ------
    CaseError
        When the text does not parse (the message gives the line and column), is empty, is
        larger than :data:`MAX_YAML_BYTES` or expands (aliases counted as what they stand
        for) to more than :data:`MAX_YAML_VALUES` values, or its top level is not a mapping.
    """
    if len(text) > MAX_YAML_BYTES:
        raise CaseError(path, [("", f"{len(text):,} characters; expected a YAML file of at most "
                                f"{MAX_YAML_BYTES:,}")])
    try:
        data = load_yaml(text)
    except yaml.MarkedYAMLError as exc:
        raise CaseError(path, [("", _yaml_message(exc))]) from None
    except yaml.YAMLError as exc:
        raise CaseError(path, [("", f"YAML does not parse: {exc}")]) from None
    if data is None:
        raise CaseError(path, [("", "the file is empty; expected a mapping of sections")])
    if _expanded_size(data, MAX_YAML_VALUES) > MAX_YAML_VALUES:
        raise CaseError(path, [("", f"expands to more than {MAX_YAML_VALUES:,} values (YAML "
                                "aliases counted as the values they stand for); expected a "
                                "case or sweep file of ordinary size")])
    if not isinstance(data, dict):
        raise CaseError(
            path,
            [("", f"the top level is a {type(data).__name__}; expected a mapping of sections "
                  "(vehicle:, initial:, constraints:, ...)")],
        )
    bad_keys = [k for k in data if not isinstance(k, str)]
    if bad_keys:
        raise CaseError(path, [(str(bad_keys[0]), "expected a section name (text)")])
    return data


def parse_case_text(text: str, path: Path | str) -> tuple[CaseConfig, Case]:
    """Check case text and resolve it.

    Parameters
    ----------
    text
        YAML text of a case.
    path
        Where it lives: relative vehicle paths and the default name come from it.

    Returns
    -------
    tuple
        The checked :class:`CaseConfig` and the domain :class:`Case`.

    Raises
    ------
    CaseError
        For every kind of problem, with the file and fields named.
    """
    path = Path(path)
    data = read_yaml_mapping(text, path)
    try:
        config = CaseConfig.model_validate(data)
    except ValidationError as exc:
        raise CaseError(path, validation_problems(exc, CaseConfig)) from None
    try:
        case = config.to_domain(path)
    except CaseFieldError as exc:
        raise CaseError(exc.file or path, exc.problems) from None
    return config, case


def load_case(path: Path | str) -> LoadedCase:
    """Read, check and resolve a case file.

    Parameters
    ----------
    path
        The case file (YAML).

    Returns
    -------
    LoadedCase
        Text, hash, configuration and domain case.

    Raises
    ------
    CaseError
        When the file is missing or unreadable, the YAML does not parse, the top level is not
        a mapping, a key is unknown, a value has the wrong dimension or no unit, a limit is
        not a positive finite value, the atmosphere cannot meet the initial condition, the
        vehicle file is missing or wrong, or a resource setting is absurd.
    """
    path = Path(path)
    text, sha256 = _read_text(path)
    config, case = parse_case_text(text, path)
    return LoadedCase(path=path, text=text, sha256=sha256, config=config, case=case)
