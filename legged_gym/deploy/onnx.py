"""An exported network run by onnxruntime on the CPU, as the robot's computer runs it."""

import os

import numpy as np

from legged_gym.deploy.student import StudentRuntime


class OnnxModule:
    """One exported network in onnxruntime: keyword NumPy inputs, in the export's shapes → its outputs."""

    def __init__(self, path: str):
        import onnxruntime as ort

        if not os.path.isfile(path):
            raise ValueError(f"{path} not found (play.py exports it beside the metadata)")
        self.session = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
        self.inputs = [i.name for i in self.session.get_inputs()]

    def __call__(self, **inputs) -> list:
        return self.session.run(None, {name: np.asarray(inputs[name], dtype=np.float32) for name in self.inputs})


def teacher_network(metadata_path: str) -> OnnxModule:
    """The teacher's network, exported beside its metadata as <name>.onnx."""
    return OnnxModule(os.path.splitext(metadata_path)[0] + ".onnx")


def student_runtime(metadata_path: str, metadata: dict):
    """The student's encoder and actor, exported beside its metadata, in a StudentRuntime."""
    folder = os.path.dirname(metadata_path)
    encoder, actor = (OnnxModule(os.path.join(folder, metadata["modules"][key]["onnx"]))
                      for key in ("encoder", "actor"))
    return StudentRuntime(metadata, encoder, actor)
