"""The depth student's two networks run the way the robot runs them.

The export splits the student (rsl_rl_ext/export_student.py): the encoder (both depth images,
proprio, b_t and the GRU state → the depth latent z, the predicted heading Δψ̂, the new GRU state)
runs once per new frame, 10 Hz; the actor (proprio, history, z, Δψ̂ → action) at every control
step with the latest frame's z and Δψ̂. This holds that state between the calls. The networks are
given as callables on NumPy arrays (onnxruntime sessions in sim2sim.py), with the export's shapes.
"""

import numpy as np


class StudentRuntime:
    """`act(obs, ego, exo, remote_flag, fresh)` → the action of one control step."""

    def __init__(self, metadata: dict, encoder, actor):
        shapes = metadata["modules"]["encoder"]["inputs"]
        self.hidden_shape = tuple(shapes["hidden"])
        self.image_shape = tuple(shapes["ego"])
        outputs = metadata["modules"]["encoder"]["outputs"]
        self.latent_shape, self.yaw_shape = tuple(outputs["depth_latent"]), tuple(outputs["yaw"])
        self.encoder, self.actor = encoder, actor
        self.reset()

    def reset(self):
        """A new episode: GRU state zero and no frame encoded yet (the first step encodes what it has)."""
        self.hidden = np.zeros(self.hidden_shape, dtype=np.float32)
        self.latent = np.zeros(self.latent_shape, dtype=np.float32)
        self.yaw = np.zeros(self.yaw_shape, dtype=np.float32)
        self.encoded = False

    def act(self, obs: dict, ego: np.ndarray, exo: np.ndarray, remote_flag: float, fresh: bool) -> np.ndarray:
        """obs: the Observer's proprio and history; ego, exo: the delivered images (h, w) (a dropped
        remote frame is zeros, b_t = 0); fresh: a new frame arrived at this step."""
        proprio = np.asarray(obs["proprio"], dtype=np.float32)[None]
        if fresh or not self.encoded:
            image = lambda x: np.asarray(x, dtype=np.float32).reshape(self.image_shape)  # noqa: E731
            flag = np.full((1, 1), remote_flag, dtype=np.float32)
            self.latent, self.yaw, self.hidden = self.encoder(ego=image(ego), exo=image(exo), proprio=proprio,
                                                              remote_flag=flag, hidden=self.hidden)
            self.encoded = True
        history = np.asarray(obs["history"], dtype=np.float32)[None]
        return self.actor(proprio=proprio, history=history, depth_latent=self.latent, yaw=self.yaw)[0][0]
