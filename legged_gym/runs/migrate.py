"""Saved runs in today's names: a run's config.json written by an older version keeps loading.

Each entry says where a key of a saved env config lives now, or what a train config saved before a
key's default changed ran with, so play, evaluate, sim2sim and a resume take the shipped models
(pretrained/) and every older run folder as they were trained.
"""

# (section, key) then → (section, key, conversion) now.
MOVED_ENV_KEYS = {
    # The sensors' configs became task sections (exo_camera, ego_camera, remote_dropout) beside `depth`.
    ("depth", "exo_offset"): ("exo_camera", "offset", None),
    ("depth", "exo_angle_noise_deg"): ("exo_camera", "angle_range_deg", lambda a: [a] * 3),
    ("depth", "exo_angle_law"): ("exo_camera", "angle_law", None),
    ("depth", "sphere_radius"): ("exo_camera", "sphere_radius", None),
    ("depth", "sphere_law"): ("exo_camera", "sphere_law", None),
    ("depth", "exo_resample"): ("exo_camera", "resample", None),
    ("depth", "ego_pitch_range_deg"): ("ego_camera", "pitch_range_deg", None),
    ("depth", "dropout_mode"): ("remote_dropout", "mode", None),
    ("depth", "dropout_law"): ("remote_dropout", "law", None),
    # The physics steps per control step belong to the simulator's section (sim.backend.SimCfg).
    ("control", "decimation"): ("sim", "decimation", None),
}


# (section, key) of a student's env config whose default changed → the value a config saved without it ran with.
EARLIER_STUDENT_ENV_DEFAULTS = {
    # A frame reaches at most 256 worlds at once as their episode's first since issue 44 (the rest one latency
    # later); a run saved without the key gave it to all of them at once (0: no bound).
    ("depth", "max_first_frames"): 0,
}


# (section, key) of a student's train config whose default changed → the value a config saved without it ran
# with (a teacher's config has no student section and saved these algorithm keys from the start).
EARLIER_STUDENT_DEFAULTS = {
    # The students keep the teacher's ROA history encoder frozen since issue 42's variant (g); runs saved
    # before the key existed fine-tuned it (docs/decisions.md).
    ("student", "freeze_history_encoder"): False,
    # The DAgger replay runs as CUDA graphs by default since issue 44 (the PPO update's key came with its
    # default on): a run saved without the key ran the eager replay, and a resume keeps it.
    ("algorithm", "cuda_graph"): False,
    # The rollout's student and teacher pass too (checked on a card in issue 44): a run saved without the
    # key acted eagerly.
    ("algorithm", "cuda_graph_act"): False,
}


def migrate_env_cfg(saved: dict) -> dict:
    """A saved env config (a run's config.json) with its keys where today's configs have them and the earlier
    default of every changed student key it does not name. ValueError
    where it gives a key under both names with different values (an old config edited by hand): which
    one it ran with is unknown."""
    out = {section: dict(values) if isinstance(values, dict) else values for section, values in saved.items()}
    for (section, key), (new_section, new_key, convert) in MOVED_ENV_KEYS.items():
        if isinstance(out.get(section), dict) and key in out[section]:
            value = out[section].pop(key)
            value = value if convert is None else convert(value)
            target = out.setdefault(new_section, {})
            if not isinstance(target, dict):  # not a section: apply_saved_run names it
                continue
            if new_key in target and target[new_key] != value:
                raise ValueError(f"env_cfg gives {section}.{key} (the older name) and {new_section}.{new_key} "
                                 f"with different values ({value!r}, {target[new_key]!r}): keep one")
            target[new_key] = value
    for (section, key), value in EARLIER_STUDENT_ENV_DEFAULTS.items():
        if isinstance(out.get(section), dict):  # (a teacher's env config has no depth section)
            out[section].setdefault(key, value)
    return out


def migrate_train_cfg(saved: dict) -> dict:
    """A saved train config with the earlier default of every changed key it does not name."""
    out = {section: dict(values) if isinstance(values, dict) else values for section, values in saved.items()}
    if not isinstance(out.get("student"), dict):
        return out
    for (section, key), value in EARLIER_STUDENT_DEFAULTS.items():
        if isinstance(out.get(section), dict):
            out[section].setdefault(key, value)
    return out


def migrate_run(config: dict) -> dict:
    """A run's config.json (task, env and train configs, ...) with its env and train configs migrated."""
    out = dict(config)
    if isinstance(config.get("env_cfg"), dict):
        out["env_cfg"] = migrate_env_cfg(config["env_cfg"])
    if isinstance(config.get("train_cfg"), dict):
        out["train_cfg"] = migrate_train_cfg(config["train_cfg"])
    return out
