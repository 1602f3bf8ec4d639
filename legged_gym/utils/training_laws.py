"""The laws a student is trained under, as a choice (train.py --laws): the paper's text or the released code's.

- "paper" (the default): the task's own settings, which follow the paper's text: remote dropout with
  P_drop, then at least T_d, then P_reconnect; the exo pose redrawn at every depth frame, uniform in
  the ball of radius R_s^t; 20 ms of visual latency; pushes added to the base velocity.
- "reference": what the released code trains (Remy-Rahem-UdeS/multiview-parkour at b27729b, with its
  README's student commands): the toggle dropout law; the released code's exo angles and cube-root
  sphere law; the exo pose drawn once per env for the run at R_s^t = 0 (the table's models,
  `--third_person_fixed --third_person_displacement_radius 0.0`) and redrawn at every depth frame
  for R_s^t > 0; the frame before the newest delivered to the policy (100 ms older); pushes that set
  the base velocity; the drawn friction as the robot's material, averaged with the terrain's 1.0 at
  the contact (Isaac Gym's PhysX). The sensors' "reference" laws are the ones the evaluation protocol of that name
  applies (legged_gym/sensors, legged_gym/eval/protocols.py): one name for the released code's laws.

Each setting and its source: docs/protocols.md, "Training laws" (tests/test_training_laws.py checks
that table against the configs built here). The law set's name stays in the env config
(`env.training_laws`), so the run's config.json, its export's metadata and its evaluations say which
laws trained it, and a resume keeps them.
"""

TRAINING_LAWS = ("paper", "reference")

# The released training's settings where they differ from the task's: (section, key) → value.
_REFERENCE_SETTINGS = {
    ("remote_dropout", "law"): "reference",
    ("exo_camera", "angle_law"): "reference",
    ("exo_camera", "sphere_law"): "reference",
    ("depth", "latency_steps"): 5,
    ("domain_rand", "push_mode"): "set",
    ("domain_rand", "friction_law"): "average",
}


def apply_training_laws(env_cfg, laws: str):
    """Put a student task's env config under the law set `laws` (in place) and record its name. Call it
    once R_s^t is set: under "reference" the exo pose is held for the run at R_s^t = 0 and redrawn at
    every depth frame otherwise. "paper" keeps the task's settings."""
    if laws not in TRAINING_LAWS:
        raise ValueError(f"unknown training laws {laws!r}; choose from {list(TRAINING_LAWS)}")
    env_cfg.env.training_laws = laws
    if laws == "reference":
        for (section, key), value in _REFERENCE_SETTINGS.items():
            setattr(getattr(env_cfg, section), key, value)
        exo = env_cfg.exo_camera
        radii = exo.sphere_radius if isinstance(exo.sphere_radius, (list, tuple)) else (exo.sphere_radius,)
        exo.resample = "frame" if max(radii) > 0 else "run"
    return env_cfg
