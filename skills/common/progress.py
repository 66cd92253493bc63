"""A progress bar for stable-baselines3 training that shows what training is judged by.

SB3's own bar needs ``rich``, which is not a dependency; this one uses ``tqdm`` and shows
the success rate of the last episodes (read from ``info["is_success"]``), so a user
watching a long run sees whether it is learning, not only how far it has gone.
"""

from __future__ import annotations

from typing import Any


def progress_callback(total: int, description: str, window: int = 100) -> Any:
    """A ``BaseCallback`` with a tqdm bar over ``total`` env steps and the success rate of
    the last ``window`` episodes."""
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm.auto import tqdm

    class Progress(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = tqdm(total=total, desc=description, unit="step")
            self.hits: list[bool] = []

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs if self.training_env else 1)
            for info, done in zip(self.locals.get("infos", []), self.locals.get("dones", []),
                                  strict=False):
                if done:
                    self.hits = (self.hits + [bool(info.get("is_success"))])[-window:]
                    # refresh=False: the bar redraws at its own pace, not at every episode
                    self.bar.set_postfix(success=f"{sum(self.hits) / len(self.hits):.0%}",
                                         refresh=False)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return Progress()
