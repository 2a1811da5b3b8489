"""A unit's model file, loaded and checked: the zoo algorithm a name stands for (:func:`algorithm`), the record
kept beside a unit (:data:`UNIT_RECORD`), and :func:`load_unit`, which refuses a file that is not the unit asked
for.

Training units is :mod:`sb3_mac.experiments.unit_training`'s job; this module imports neither the runner nor the
learner table, so what a robot trial runs (:func:`~sb3_mac.experiments.robot_trials.trial_code_key`) does not
depend on how units are trained.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from mac_envs import check_grid
from mac_envs.contract import ENV_IDS
from sb3_mac.experiments.formatting import size_name


def algorithm(algo: str):
    """The model class of a zoo algorithm name (``foster_ac``, ``ppo``, ``dqn``, ...): the zoo's own ``ALGOS``,
    with FosterAC registered, the same table the runner trains with."""
    from sb3_mac.zoo import register

    register()
    from rl_zoo3 import ALGOS

    try:
        return ALGOS[algo]
    except KeyError:
        raise ValueError(f"algo must be one of the zoo's algorithms {sorted(ALGOS)}; got {algo!r}") from None


#: The record of a unit, beside its model file: ``{"algo", "role", "grid", "unit_hash", "model"}``.
UNIT_RECORD = "unit.json"


def unit_record_path(path: str | Path) -> Path:
    """Where the record of the unit in model file ``path`` is kept: :data:`UNIT_RECORD` in its folder."""
    return Path(path).parent / UNIT_RECORD


def read_unit_record(path: str | Path) -> dict[str, Any] | None:
    """The record of the unit in model file ``path``, or None if it has none.

    :raises UnitMismatch: if the record is unreadable or incomplete.
    """
    from sb3_mac.mac.units import UnitMismatch

    record = unit_record_path(path)
    if not record.exists():
        return None
    try:
        fields = json.loads(record.read_text())
        fields["grid"] = check_grid(tuple(fields["grid"]))
        if not all(isinstance(fields[k], str) for k in ("algo", "role", "unit_hash", "model")):
            raise TypeError("a field is not a string")
    except (OSError, ValueError, KeyError, TypeError) as error:
        message = f"{record}: not a readable unit record ({error}); delete its run folder to retrain"
        raise UnitMismatch(message) from None
    return fields


def _describe(algo: str, role: str, grid) -> str:
    return f"a {role} unit {size_name(grid)} ({algo})"


def load_unit(path: str | Path, algo: str, role: str, grid=None, recorded: bool | None = True) -> Any:
    """Load the unit in model file ``path`` as the ``algo`` ``role`` unit of ``grid``, checked; set its
    ``mac_role``, ``mac_grid`` and ``mac_hash``.

    Checked: its record (:data:`UNIT_RECORD`, beside it) names this algorithm, role and grid (``grid`` None:
    the record's), and this file; the model has the role's spaces, and the grid it was built for (FosterAC's
    ``env_grid``) is ``grid``; its weights' :func:`~sb3_mac.mac.units.unit_hash` is the recorded one. A
    swapped file (another unit's weights), a unit filed under another grid, or one asked for in another role
    (a camera unit as a navigation unit, even of the same grid) is refused.

    :param recorded: whether the file must have a record (True), has none yet (False: a unit not recorded yet;
        the hash is then the file's own, and ``grid`` must be given), or is checked against its record where it
        has one (None: a unit of a run that may not record its units).
    :raises UnitMismatch: naming the file, what was expected and what was found.
    """
    from sb3_mac.mac.units import UnitMismatch, check_unit, recorded_grids, unit_hash

    path = Path(path)
    if role not in ENV_IDS:
        raise ValueError(f"role must be one of {tuple(ENV_IDS)}, got {role!r}")
    record = None if recorded is False else read_unit_record(path)
    if recorded is True and record is None:
        raise UnitMismatch(f"{path}: no unit record ({unit_record_path(path).name}) beside it; cannot check it")
    if grid is None:
        if record is None:
            raise ValueError(f"load_unit({path}): pass the unit's grid")
        grid = record["grid"]
    grid = check_grid(grid)
    asked = _describe(algo, role, grid)
    if record is not None:
        filed = _describe(record["algo"], record["role"], record["grid"])
        if filed != asked:
            raise UnitMismatch(f"{unit_record_path(path)} records {filed}; asked for {asked} ({path})")
        if record["model"] != path.name:
            raise UnitMismatch(f"{unit_record_path(path)} records the model {record['model']}, not {path.name}")
    try:
        model = algorithm(algo).load(path, device="cpu")
    except Exception as error:  # any reason it does not load is the file's
        raise UnitMismatch(f"{path}: cannot load it as {asked}: {error}") from None
    try:
        check_unit(model, role)
    except ValueError as error:
        raise UnitMismatch(f"{path}: {error}; expected {asked}") from None
    for where, own in recorded_grids(model):
        if own != grid:
            raise UnitMismatch(
                f"{path} holds a unit of grid {size_name(own)} ({where}); expected {size_name(grid)}"
                f" ({asked}): the file is another unit's; delete its run folder to retrain"
            )
    digest = unit_hash(model, role, grid)
    if record is not None and digest != record["unit_hash"]:
        raise UnitMismatch(
            f"{path} is not the unit recorded in {unit_record_path(path)}: its weights' unit hash as {asked} is "
            f"{digest}; expected {record['unit_hash']}. The file was replaced; delete its run folder to retrain"
        )
    model.mac_role, model.mac_grid, model.mac_hash = role, grid, digest
    return model
