"""legged_gym-style configuration: nested classes whose attributes are the defaults.

A config is a class tree (`class env: num_envs = 4096`), subclassed to override values.
`BaseConfig()` instantiates every nested class, so an instance can be edited per run without
touching the class defaults, and `class_to_dict` turns it into the plain dict that rsl-rl and
the log folder (`config.json`) take.
"""

import dataclasses
import inspect
import json
import math


class BaseConfig:
    def __init__(self):
        _instantiate_members(self)


def _instantiate_members(obj):
    for name in dir(obj):
        if name.startswith("__"):
            continue
        value = getattr(obj, name)
        if inspect.isclass(value):
            member = _instance(value)
            setattr(obj, name, member)
            _instantiate_members(member)


def _instance(cls):
    """A section's instance. A dataclass section (a sensor's own config, subclassed in a task) takes
    the values its subclass body sets: the dataclass's __init__ alone would reset them to the
    parent's defaults."""
    if dataclasses.is_dataclass(cls):
        return cls(**{f.name: getattr(cls, f.name) for f in dataclasses.fields(cls) if f.init and hasattr(cls, f.name)})
    return cls()


def class_to_dict(obj) -> dict:
    """Plain-data view of a config instance (callables and private names dropped)."""
    if not hasattr(obj, "__dict__") and not inspect.isclass(obj):
        return obj
    out = {}
    for name in dir(obj):
        if name.startswith("_") or isinstance(getattr(type(obj), name, None), property):  # derived, not set
            continue
        value = getattr(obj, name)
        if callable(value) and not inspect.isclass(value):
            continue
        if isinstance(value, (list, tuple)):
            out[name] = [class_to_dict(v) for v in value]
        elif hasattr(value, "__dict__") or inspect.isclass(value):
            out[name] = class_to_dict(value)
        else:
            out[name] = value
    return out


def update_from_dict(obj, values: dict, path: str = ""):
    """Recursively overwrite config attributes from a dict (e.g. a saved config.json), each value checked as
    `set_value` checks one (checked_value), since a corrupt file would otherwise fail far from here or run
    with a wrong value. A key the config does not have is a KeyError naming it: set, it would be silently
    ignored by the code. `path` prefixes the keys the errors name (e.g. "env_cfg.")."""
    for key, value in values.items():
        dotted = f"{path}{key}"
        if not hasattr(obj, key):
            raise KeyError(f"{dotted}: the saved config sets it, but this version's config has no such key")
        current = getattr(obj, key)
        if isinstance(value, dict) and _is_section(current):  # its keys, each checked
            update_from_dict(current, value, f"{dotted}.")
            continue
        setattr(obj, key, checked_value(dotted, current, value))


def _is_section(value) -> bool:
    """A config section: a nested class's instance or a dataclass (a dict is a key's value, set whole)."""
    return hasattr(value, "__dict__")


# Keys that also take a value of another type than their default's (by SECTION.KEY, the config's last two
# names): load_run is -1 (the latest run) or a run's name; delay_switch_env_steps is None under train.py --delay
# (the delay from the first step).
ALSO_TAKES = {"runner.load_run": str, "control.delay_switch_env_steps": type(None)}


def checked_value(dotted: str, current, value):
    """`value` for the key `dotted` whose default is `current`, keeping the default's type (an int stays an
    int, an int given for a float becomes a float, a string key takes a number or a boolean as its text; a
    list for a tuple); a key whose default is None has no type to keep, and the code that reads it checks it
    (the terrain's, terrain.task_terrain_cfg). ValueError naming the key for a value of another type (ALSO_TAKES
    aside), a section given as a single value, or a NaN or infinite number (which no setting takes)."""
    if _is_section(current):  # named by its value: its default's repr is an object's address
        raise ValueError(f"{dotted}: expected a section of keys (a JSON object), got {value!r}")
    if isinstance(current, str) and isinstance(value, (bool, int, float)):
        value = json.dumps(value)  # a string key takes the text as typed (head_velocity=true)
    if isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not _all_finite(value):
        raise ValueError(f"{dotted}: expected a finite number, got {value!r}")
    also = ALSO_TAKES.get(".".join(dotted.split(".")[-2:]))
    if current is not None and type(value) is not type(current) and type(value) is not also and not (
            isinstance(current, (list, tuple)) and isinstance(value, list)):
        raise ValueError(f"{dotted}: expected a {type(current).__name__} like its default {current!r}, got {value!r}")
    return value


def _all_finite(value) -> bool:
    """No NaN or infinity in a value (a number, or the numbers of a list or a dict)."""
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, (list, tuple, dict)):
        return all(map(_all_finite, value.values() if isinstance(value, dict) else value))
    return True


def assignment_text(dotted: str, value) -> str:
    """SECTION.KEY=VALUE as typed on a command line (JSON for what is not a string), for records."""
    return f"{dotted}={value if isinstance(value, str) else json.dumps(value)}"


def set_value(cfg, dotted: str, value):
    """``cfg.<section>.<key> = value`` for a key the config has, the value checked and converted as
    checked_value says. KeyError or ValueError naming the key."""
    *sections, key = dotted.split(".")
    obj = cfg
    for i, section in enumerate(sections):
        obj = getattr(obj, section, None)
        if obj is None or not hasattr(obj, "__dict__"):
            raise KeyError(f"{dotted}: the config has no section {'.'.join(sections[:i + 1])}")
    if not sections or not hasattr(obj, key) or callable(getattr(obj, key)):
        raise KeyError(f"{dotted}: the config has no such key")
    setattr(obj, key, checked_value(dotted, getattr(obj, key), value))
