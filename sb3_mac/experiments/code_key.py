"""The code part of a cache key: a hash of the modules a result depends on, and of the libraries' versions.

A cached result (a training run, a trained unit, a robot trial) may be reused only if it was made by the same
code. :func:`code_key` hashes, for a set of root modules, every module of this project (``sb3_mac`` and
``mac_envs``) that they import, directly or through each other, at module level or inside functions (their
import closure), together with the versions of the libraries they run on (:data:`LIBRARIES`).

A package that is only the parent of an imported module (``sb3_mac`` and ``sb3_mac.tabular`` for
``from sb3_mac.tabular.base import TabularAlgorithm``, or for ``from sb3_mac.tabular import updates``) is hashed,
since its ``__init__`` runs, but what it imports is not followed: the importing code uses only the module it
named. A package imported for a name of its own (``import sb3_mac``, ``from sb3_mac.zoo import register``) is
followed like any module. So one tabular learner's key does not hold its siblings that ``sb3_mac.tabular``
re-exports, nor FosterAC, which ``sb3_mac`` re-exports.

Each training run has the key of its own learner (:func:`run_code_key`): the learner's module (the zoo
registration's table, :data:`sb3_mac.zoo.ZOO_ALGORITHMS`; none for the zoo's own algorithms, SB3's, whose code
the library versions cover), the modules every run shares (:data:`TRAINING_MODULES`) and any module the run's
hyperparameters name (the place-cell extractor of the ``*_placecells`` rows). The zoo registers our learners by
module name (``importlib``), so the shared modules' closure holds none of them: editing one learner moves the
keys of its own runs only.

Each module is hashed by its syntax tree with docstrings left out, so an edited comment, docstring or
formatting leaves the key as it was, while any change to what the code does gives a new key. Nothing is
imported to compute it: the sources are read and parsed.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib.metadata
import importlib.util
from collections.abc import Iterable
from pathlib import Path

#: The packages whose modules are followed and hashed; other imports are covered by :data:`LIBRARIES`.
OWN_PACKAGES = ("sb3_mac", "mac_envs")
#: The libraries whose versions are part of every code key: the learners' (SB3, torch, numpy), the envs'
#: (gymnasium), the zoo's that builds every run (rl_zoo3) and numba's, which compiles the hot loops.
LIBRARIES = ("stable-baselines3", "torch", "numpy", "gymnasium", "rl_zoo3", "numba")
#: The modules every training run depends on besides its learner: the grid envs (and their batched VecEnv),
#: the exhaustive evaluation that decides "solved", and the callback that runs it.
RUN_MODULES = ("mac_envs", "mac_envs.grid_vec_env", "sb3_mac.evaluation", "sb3_mac.callbacks")
#: The roots every training run's code key shares: the zoo manager that builds and trains every learner (its
#: closure holds the zoo registration and the config lookup, and no learner: the zoo imports ours by name) and
#: :data:`RUN_MODULES`.
TRAINING_MODULES = ("sb3_mac.zoo.manager", *RUN_MODULES)


def learner_module(algo: str) -> str | None:
    """The module of ours that defines the zoo algorithm ``algo`` (:data:`sb3_mac.zoo.ZOO_ALGORITHMS`), or None for
    any other algorithm (the zoo's own, SB3's: the library versions cover its code).

    :param algo: a zoo algorithm name, e.g. ``"foster_ac"`` or ``"ppo"``.
    """
    from sb3_mac.zoo import algorithm_module

    return algorithm_module(algo)


def run_roots(algo: str, modules: Iterable[str] = ()) -> tuple[str, ...]:
    """The roots of the code key of a training run of ``algo``: its learner's module (:func:`learner_module`),
    :data:`TRAINING_MODULES` and ``modules``.

    :param algo: the zoo name of the run's algorithm.
    :param modules: further modules of ours the run uses (those its hyperparameters name, e.g.
        ``sb3_mac.place_cells`` for an SB3 policy over the place-cell extractor).
    """
    own = learner_module(algo)
    return tuple(dict.fromkeys([*([own] if own else []), *TRAINING_MODULES, *modules]))


@functools.cache
def run_code_key(algo: str, modules: tuple[str, ...] = ()) -> str:
    """The code key of a training run of ``algo`` (the hash of :func:`run_roots`' closure and of the library
    versions), computed once per process for each ``algo`` and ``modules``.

    :param algo: the zoo name of the run's algorithm.
    :param modules: further modules of ours the run uses (see :func:`run_roots`).
    :raises ValueError: for an ``algo`` that is not a non-empty string, or a module that is not one of ours.
    """
    if not isinstance(algo, str) or not algo:
        raise ValueError(f"algo must be a zoo algorithm name (a non-empty string), got {algo!r}")
    return code_key(run_roots(algo, modules))


def _is_own(name: str) -> bool:
    return name.split(".")[0] in OWN_PACKAGES


def is_own_module(name: str) -> bool:
    """Whether ``name`` is one of our modules (of :data:`OWN_PACKAGES`) with a source file: a possible root."""
    return isinstance(name, str) and _is_own(name) and _source_file(name) is not None


@functools.cache
def _source_file(module: str) -> Path | None:
    """The source file of one of our modules (a package's ``__init__.py``), or None if there is none."""
    try:
        spec = importlib.util.find_spec(module)
    except (ImportError, ValueError):
        return None
    if spec is None or spec.origin is None or not spec.origin.endswith(".py"):
        return None
    return Path(spec.origin)


def _resolve(module: str, node: ast.ImportFrom, is_package: bool) -> str:
    """The absolute module name of a (possibly relative) ``from ... import`` in ``module``."""
    if not node.level:
        return node.module or ""
    parts = module.split(".")
    base = parts if is_package else parts[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


@functools.cache
def _parsed(module: str) -> tuple[ast.Module, bool] | None:
    path = _source_file(module)
    if path is None:
        return None
    return ast.parse(path.read_text(), filename=str(path)), path.name == "__init__.py"


def _imports(module: str) -> tuple[frozenset[str], frozenset[str]]:
    """``(named, parents)``: our modules that ``module`` imports by name anywhere in its source (also inside
    functions and ``if`` blocks), and the packages above them that the imports run without naming them."""
    parsed = _parsed(module)
    if parsed is None:
        return frozenset(), frozenset()
    tree, is_package = parsed
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, node, is_package)
            # ``from package import submodule`` imports the submodule; any other name comes from the package itself
            submodules = [f"{base}.{alias.name}" for alias in node.names if _source_file(f"{base}.{alias.name}")]
            found.update(submodules)
            if len(submodules) < len(node.names):
                found.add(base)
    named = {name for name in found if _is_own(name) and _source_file(name)}
    parents: set[str] = set()
    for name in named:
        parts = name.split(".")  # importing a.b.c runs a and a.b too
        parents.update(".".join(parts[:i]) for i in range(1, len(parts)) if _source_file(".".join(parts[:i])))
    named.discard(module)
    return frozenset(named), frozenset(parents - named - {module})


def direct_imports(module: str) -> frozenset[str]:
    """Our modules that ``module`` imports anywhere in its source (also inside functions and ``if`` blocks),
    with the packages above them (which the import runs)."""
    named, parents = _imports(module)
    return named | parents


def import_closure(roots: Iterable[str]) -> tuple[str, ...]:
    """Every one of our modules that ``roots`` import, directly or indirectly, the roots included, sorted.

    A module's imports are followed; a package that is only the parent of an imported module is included (its
    ``__init__`` runs) without following its own imports (see the module docstring).

    :param roots: module names; each must be one of our modules with a source file.
    :raises ValueError: for a root that is not one of our modules.
    """
    todo = list(roots)
    for root in todo:
        if not isinstance(root, str) or not _is_own(root) or _source_file(root) is None:
            raise ValueError(f"{root!r} is not a module of {' or '.join(OWN_PACKAGES)} with a source file")
    followed: set[str] = set()
    parents: set[str] = set()
    while todo:
        module = todo.pop()
        if module in followed:
            continue
        followed.add(module)
        named, above = _imports(module)
        todo.extend(named - followed)
        parents.update(above)
    return tuple(sorted(followed | parents))


class _StripDocstrings(ast.NodeTransformer):
    def _strip(self, node: ast.AST) -> ast.AST:
        self.generic_visit(node)
        body = getattr(node, "body", None)
        if (
            body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            node.body = body[1:] or [ast.Pass()]
        return node

    visit_Module = visit_FunctionDef = visit_AsyncFunctionDef = visit_ClassDef = _strip


@functools.cache
def module_hash(module: str) -> str:
    """SHA-256 of one module's syntax tree without docstrings (comments and formatting never reach it)."""
    parsed = _parsed(module)
    if parsed is None:
        raise ValueError(f"{module!r} has no source file to hash")
    tree = _StripDocstrings().visit(ast.parse(ast.unparse(parsed[0])))
    return hashlib.sha256(ast.dump(tree, annotate_fields=False).encode()).hexdigest()


def library_versions() -> dict[str, str]:
    """The installed versions of :data:`LIBRARIES` ("none" where one is not installed)."""
    versions = {}
    for name in LIBRARIES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "none"
    return versions


def code_key(roots: Iterable[str], length: int = 12) -> str:
    """The hash of the import closure of ``roots`` (see :func:`import_closure`) and of the libraries' versions.

    :param roots: our modules the result depends on (e.g. :func:`run_roots`: a learner's module and
        :data:`TRAINING_MODULES`).
    :param length: hex digits to keep, 8 to 64.
    :return: ``length`` hex digits.
    """
    if isinstance(length, bool) or not isinstance(length, int) or not 8 <= length <= 64:
        raise ValueError(f"length must be an integer from 8 to 64, got {length!r}")
    closure = import_closure(roots)
    payload = "\n".join([*(f"{m} {module_hash(m)}" for m in closure), *map(str, sorted(library_versions().items()))])
    return hashlib.sha256(payload.encode()).hexdigest()[:length]


def source_commit(folder: str | Path | None = None) -> str | None:
    """The git commit the running code was checked out at, with ``+dirty`` when the work tree differs from it,
    or None outside a git checkout (an installed wheel): recorded beside results, never part of a key.

    :param folder: a folder inside the checkout; default this package's.
    """
    import subprocess

    where = Path(folder) if folder is not None else Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=where,
                               capture_output=True, text=True, timeout=10)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip()[:12] + ("+dirty" if dirty.stdout.strip() else "")
