"""The worst member's outcome of every lattice row: one payoff table from a population's.

A population policy meets one of several opponents, drawn per episode, and cannot tell
which from its first observation. Payoff tables of the same scenes against each member
(:mod:`baselines.lattice_oracle`, one ``--base-seed`` and lattice, one ``--opponent`` each)
hold every row's outcome against every member. This module keeps, per scene and row, the
worst of them: the largest Q (eq. 15), a collision against any member, the largest of the
other car's Q and safety-zone penalty. A net fitted on that table
(:mod:`baselines.table_qnet`) and a critic of its unsafe rows (:mod:`baselines.table_critic`)
make a policy for the whole population (issue 18, item 5)::

    for m in nominal gap_acceptance gtp ppo sac; do
        python -m baselines.lattice_oracle --episodes 6000 --base-seed 41 --opponent $m \\
            --lattice-of models/dqn_oneshot_population_shielded.zip --save t41_$m.npz
    done
    python -m baselines.table_worst t41_*.npz --out t41_worst.npz
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

WORST_OF = ("Q", "opponent_Q", "opponent_safety_zone", "reference_Q")
"""The fields kept as their largest value over the members (larger is worse)."""
SHARED = ("seeds", "obs", "lattice")
"""The fields every member's table must hold equal: the same scenes on the same lattice."""


def worst_table(
    tables: Sequence[Mapping[str, np.ndarray]], members: Sequence[str]
) -> dict[str, np.ndarray]:
    """The table of the worst outcome per scene and row over ``tables`` (one per member).

    Args:
        tables: payoff tables of :func:`baselines.lattice_oracle.payoff_table`, each with
            ``seeds``, ``obs``, ``lattice``, ``Q`` and ``collision``.
        members: the member (opponent) of each table, for the record.

    Returns:
        ``seeds``, ``obs``, ``lattice`` (shared), ``Q``, ``opponent_Q``,
        ``opponent_safety_zone``, ``reference_Q`` (their largest over the members, for the
        fields every table has), ``collision`` (any member), ``members`` (JSON).

    Raises:
        ValueError: fewer than two tables, a count of members that does not match, a
            missing field, or tables of other scenes or another lattice than the first.
    """
    if len(tables) < 2:
        raise ValueError(f"a population needs at least 2 members' tables, got {len(tables)}")
    if len(members) != len(tables):
        raise ValueError(f"{len(members)} member names for {len(tables)} tables")
    for name, table in zip(members, tables, strict=True):
        missing = {*SHARED, "Q", "collision"} - set(table)
        if missing:
            raise ValueError(f"the table of {name!r} lacks {sorted(missing)}")
        for key in SHARED:
            if not np.array_equal(np.asarray(table[key]), np.asarray(tables[0][key])):
                raise ValueError(
                    f"the table of {name!r} has other {key} than {members[0]!r}'s: the "
                    "members' tables must hold the same scenes on the same lattice"
                )
    out = {key: np.asarray(tables[0][key]) for key in SHARED}
    for key in WORST_OF:
        if all(key in t for t in tables):
            out[key] = np.max(np.stack([np.asarray(t[key]) for t in tables]), axis=0)
    out["collision"] = np.any(np.stack([np.asarray(t["collision"]) for t in tables]), axis=0)
    out["members"] = np.array(json.dumps(list(members)))
    return out


def member_name(path: str | Path) -> str:
    """A table's member from its file name: the part after the first ``_``
    (``t41_gtp.npz``: ``gtp``; ``t41_gap_acceptance.npz``: ``gap_acceptance``)."""
    stem = Path(path).stem
    return stem.split("_", 1)[1] if "_" in stem else stem


def main(argv: Sequence[str] | None = None) -> int:
    from baselines.lattice_oracle import save_table

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("tables", nargs="+", help="one payoff table (.npz) per member")
    p.add_argument("--out", required=True, help="the worst-outcome table (.npz)")
    a = p.parse_args(argv)
    try:
        tables = []
        for path in a.tables:
            with np.load(path) as f:
                tables.append({k: f[k] for k in f.files})
        table = worst_table(tables, [member_name(t) for t in a.tables])
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    save_table(table, a.out)
    unsafe = (table["collision"] | (table["Q"] > 1.0)).mean()
    print(
        f"wrote {a.out}: {len(table['seeds'])} scenes, {unsafe:.1%} of rows unsafe against some member"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
