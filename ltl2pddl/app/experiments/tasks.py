"""The instructions of the experiments: per domain and family, a fixed list of training
tasks and a disjoint list of unseen ones for generalisation.

Tasks depend on the domain, the family and their index only, never on a method or a
seed, so every method is measured on the same instructions, and the S seeds repeat the
same tasks with other data, exploration and starts.
"""

from __future__ import annotations

import zlib
from typing import Literal

from ltl2pddl.core.symbols import Atom
from ltl2pddl.ltl.samplers import FAMILIES, Family, Task, sample_tasks

Split = Literal["train", "new"]


def _seed(domain: str, family: str, split: str) -> int:
    return zlib.crc32(f"ltl2pddl-experiments:{domain}:{family}:{split}".encode())


def task_list(domain: str, family: Family, split: Split, n: int, atoms: list[Atom]
              ) -> list[Task]:
    """``n`` tasks of ``family`` over ``atoms``. The unseen list avoids every training
    formula (of up to ``n`` training tasks), redrawing where a sample repeats one."""
    if split == "train":
        return sample_tasks(family, atoms, n, _seed(domain, family, "train"))
    seen = {t.text for t in sample_tasks(family, atoms, n, _seed(domain, family, "train"))}
    fresh: list[Task] = []
    pool = sample_tasks(family, atoms, 20 * n + 20, _seed(domain, family, "new"))
    for task in pool:
        if task.text not in seen and task.text not in {t.text for t in fresh}:
            fresh.append(task)
            if len(fresh) == n:
                break
    return fresh


__all__ = ["FAMILIES", "Split", "task_list"]
