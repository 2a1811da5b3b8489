"""The code part of a cache key: a hash of the modules a result depends on, and of the libraries' versions.

A cached result (a training run, a trained unit, a robot trial) may be reused only if it was made by the same
code. :func:`code_key` hashes, for a set of root modules, every module of this project (``sb3_mac`` and
``mac_envs``) that they import, directly or through each other, at module level or inside functions (their
import closure), together with the versions of stable-baselines3, torch, numpy and gymnasium.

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
#: The libraries whose versions are part of every code key.
LIBRARIES = ("stable-baselines3", "torch", "numpy", "gymnasium")
#: The modules every training run depends on besides its learner: the grid envs (and their batched VecEnv),
#: the exhaustive evaluation that decides "solved", and the callback that runs it.
RUN_MODULES = ("mac_envs", "mac_envs.grid_vec_env", "sb3_mac.evaluation", "sb3_mac.callbacks")
#: The roots of a training run's code key: the zoo manager that builds and trains every learner (its closure
#: holds FosterAC, the place cells and the zoo registration) and :data:`RUN_MODULES`.
TRAINING_MODULES = ("sb3_mac.zoo.manager", *RUN_MODULES)


@functools.cache
def training_code_key() -> str:
    """The code key of a training run (:data:`TRAINING_MODULES`), computed once per process."""
    return code_key(TRAINING_MODULES)


def _is_own(name: str) -> bool:
    return name.split(".")[0] in OWN_PACKAGES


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


def direct_imports(module: str) -> frozenset[str]:
    """Our modules that ``module`` imports anywhere in its source (also inside functions and ``if`` blocks)."""
    parsed = _parsed(module)
    if parsed is None:
        return frozenset()
    tree, is_package = parsed
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, node, is_package)
            found.add(base)
            # ``from package import submodule`` imports the submodule too
            found.update(f"{base}.{alias.name}" for alias in node.names if _source_file(f"{base}.{alias.name}"))
    own: set[str] = set()
    for name in found:
        if not _is_own(name):
            continue
        parts = name.split(".")  # importing a.b.c runs a and a.b too
        own.update(".".join(parts[: i + 1]) for i in range(len(parts)) if _source_file(".".join(parts[: i + 1])))
    own.discard(module)
    return frozenset(own)


def import_closure(roots: Iterable[str]) -> tuple[str, ...]:
    """Every one of our modules that ``roots`` import, directly or indirectly, the roots included, sorted.

    :param roots: module names; each must be one of our modules with a source file.
    :raises ValueError: for a root that is not one of our modules.
    """
    seen: set[str] = set()
    todo = list(roots)
    for root in todo:
        if not _is_own(root) or _source_file(root) is None:
            raise ValueError(f"{root!r} is not a module of {' or '.join(OWN_PACKAGES)} with a source file")
    while todo:
        module = todo.pop()
        if module in seen:
            continue
        seen.add(module)
        todo.extend(direct_imports(module) - seen)
    return tuple(sorted(seen))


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

    :param roots: our modules the result depends on (e.g. a learner's module and :data:`RUN_MODULES`).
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
