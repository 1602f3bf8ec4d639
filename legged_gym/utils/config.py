"""legged_gym-style configuration: nested classes whose attributes are the defaults.

A config is a class tree (`class env: num_envs = 4096`), subclassed to override values.
`BaseConfig()` instantiates every nested class, so an instance can be edited per run without
touching the class defaults, and `class_to_dict` turns it into the plain dict that rsl-rl and
the log folder (`config.json`) take.
"""

import dataclasses
import inspect
import json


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
    """Recursively overwrite config attributes from a dict (e.g. a saved config.json). A key the config
    does not have is a KeyError naming it: set, it would be silently ignored by the code. A value of
    another shape than its default (a list or a single value for a section, a single value for a list,
    ...) is a ValueError naming it: a corrupt file, which would fail far from here."""
    for key, value in values.items():
        if not hasattr(obj, key):
            raise KeyError(f"the saved config sets {path}{key}, which this version's config does not have")
        current = getattr(obj, key)
        if isinstance(value, dict) and hasattr(current, "__dict__"):
            update_from_dict(current, value, f"{path}{key}.")
            continue
        if current is not None and value is not None and _shape(value) != _shape(current):
            raise ValueError(f"the saved config sets {path}{key} to {value!r}, where this version's config "
                             f"holds a {_shape(current)} (default {current!r})")
        setattr(obj, key, value)


def _shape(value) -> str:
    """The shape of a config value that a saved one must share: a section, a list or a single value (a
    single value's type may differ: load_run is -1 or a run's name)."""
    if hasattr(value, "__dict__") or isinstance(value, dict):
        return "section"
    return "list" if isinstance(value, (list, tuple)) else "single value"


def assignment_text(dotted: str, value) -> str:
    """SECTION.KEY=VALUE as typed on a command line (JSON for what is not a string), for records."""
    return f"{dotted}={value if isinstance(value, str) else json.dumps(value)}"


def set_value(cfg, dotted: str, value):
    """``cfg.<section>.<key> = value`` for a key the config has, keeping its default's type (an int
    stays an int, an int given for a float becomes a float, a string key takes a number or a boolean as
    its text); a key whose default is None has no type to keep, and the code that reads it checks it (the
    terrain's, terrain.task_terrain_cfg). KeyError or ValueError naming the key."""
    *sections, key = dotted.split(".")
    obj = cfg
    for i, section in enumerate(sections):
        obj = getattr(obj, section, None)
        if obj is None or not hasattr(obj, "__dict__"):
            raise KeyError(f"{dotted}: the config has no section {'.'.join(sections[:i + 1])}")
    if not sections or not hasattr(obj, key) or callable(getattr(obj, key)):
        raise KeyError(f"{dotted}: the config has no such key")
    current = getattr(obj, key)
    if isinstance(current, str) and isinstance(value, (bool, int, float)):
        value = json.dumps(value)  # a string key takes the text as typed (head_velocity=true)
    if isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if current is not None and type(value) is not type(current) and not (
            isinstance(current, (list, tuple)) and isinstance(value, list)):
        raise ValueError(f"{dotted}: expected a {type(current).__name__} like its default {current!r}, got {value!r}")
    setattr(obj, key, value)

