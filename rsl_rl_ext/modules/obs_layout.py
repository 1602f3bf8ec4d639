"""Where each quantity sits in the flat observation vector the parkour policies read.

The policies (teacher.py, student.py) split the vector by this layout; the env that writes it
(legged_gym/envs/base/legged_robot.py) builds its buffers from the same class, so the two cannot
disagree. The learning side owns it: it is the policies' input contract, and rsl_rl_ext depends on
nothing of legged_gym.

Layout (the multi-view reference's Go2 layout, 714 values):
    [ proprio 50 | scandots 132 | priv_explicit 3 | priv_latent 29 | history 10 × 50 ]
proprio:
    0:3   base angular velocity (body frame) × 0.25
    3:5   roll, pitch
    5:7   Δψ to the current goal, Δψ to the next goal   (zeroed in the history)
    7     commanded forward speed v_cmd
    8:10  non-flat flag, flat flag
    10:22 q − q0            (MuJoCo joint order FL, FR, RL, RR × hip, thigh, calf)
    22:34 q̇ × 0.05
    34:46 previous action
    46:50 foot contacts (FL, FR, RL, RR) − 0.5
priv_explicit: base linear velocity (body frame) × 2.0  — what the estimator learns
priv_latent:   added mass, CoM offset (3), friction, s_p − 1 (12), s_d − 1 (12)  — what ROA learns
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class ObsLayout:
    n_proprio: int = 50
    n_scan: int = 132
    n_priv_explicit: int = 3
    n_priv_latent: int = 29
    history_len: int = 10
    yaw_slice: tuple = (5, 7)

    @property
    def proprio(self) -> slice:
        return slice(0, self.n_proprio)

    @property
    def scan(self) -> slice:
        start = self.n_proprio
        return slice(start, start + self.n_scan)

    @property
    def priv_explicit(self) -> slice:
        start = self.n_proprio + self.n_scan
        return slice(start, start + self.n_priv_explicit)

    @property
    def priv_latent(self) -> slice:
        start = self.priv_explicit.stop
        return slice(start, start + self.n_priv_latent)

    @property
    def history(self) -> slice:
        start = self.priv_latent.stop
        return slice(start, start + self.history_len * self.n_proprio)

    @property
    def num_obs(self) -> int:
        return self.history.stop
