"""A checkpoint that does not fit the runner's models: one line naming it, torch's load_state_dict error
on one line."""

ITEMS_SHOWN = 3
ITEM_CHARS = 160


def state_dict_mismatch(err: RuntimeError) -> str:
    """torch's multi-line "Error(s) in loading state_dict" on one line: its head and the first mismatches
    (each cut to ITEM_CHARS), with the count of the rest, so a script's error stays one line."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    if not lines:
        return type(err).__name__
    items = [item if len(item) <= ITEM_CHARS else item[: ITEM_CHARS - 1] + "…" for item in lines[1:]]
    more = len(items) - ITEMS_SHOWN
    return " ".join([lines[0], "; ".join(items[:ITEMS_SHOWN]) + (f"; and {more} more" if more > 0 else "")]).strip()


class CheckedLoad:
    """A runner mixin: rsl-rl's load onto the runner's device by default, and a ValueError naming the
    checkpoint where its weights do not fit `fitted_models()` or it lacks what `checkpoint_kinds()` names."""

    def fitted_models(self) -> str:
        raise NotImplementedError

    def checkpoint_kinds(self) -> str:
        raise NotImplementedError

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True, map_location: str | None = None
             ) -> dict:
        try:
            return super().load(path, load_cfg, strict, map_location or self.device)
        except RuntimeError as err:  # load_state_dict: missing/unexpected keys or size mismatches
            raise ValueError(f"checkpoint {path} does not fit {self.fitted_models()}: {state_dict_mismatch(err)}"
                             ) from err
        except KeyError as err:
            raise ValueError(f"checkpoint {path} is {self.checkpoint_kinds()}: missing {err}") from err
