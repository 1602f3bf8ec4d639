"""An exported network in onnxruntime, and the error every check of an export raises.

onnxruntime is imported when a network is first loaded, so the rest of the runtime needs NumPy only.
"""

import os

import numpy as np


class ExportError(ValueError):
    """An export the runtime cannot run as it is: one line naming the file and the key at fault."""


class OnnxModule:
    """One exported network in onnxruntime: keyword NumPy inputs, in the export's shapes → its outputs.
    `input_shapes` / `output_shapes`: name → shape as the file declares it (a str for a free dimension)."""

    def __init__(self, path: str):
        import onnxruntime as ort
        from onnxruntime.capi import onnxruntime_pybind11_state as ort_errors

        if not os.path.isfile(path):
            raise ExportError(f"{path} not found (play.py exports it beside the metadata)")
        unreadable = (OSError, ort_errors.InvalidProtobuf, ort_errors.InvalidGraph, ort_errors.Fail,
                      ort_errors.NoSuchFile, ort_errors.InvalidArgument, ort_errors.RuntimeException)
        try:
            self.session = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
        except unreadable as err:
            raise ExportError(f"{path}: not a readable ONNX network ({type(err).__name__}: "
                              f"{str(err).splitlines()[0][:160]})") from err
        self.input_shapes = {i.name: list(i.shape) for i in self.session.get_inputs()}
        self.output_shapes = {o.name: list(o.shape) for o in self.session.get_outputs()}
        self.inputs = list(self.input_shapes)

    def __call__(self, **inputs) -> list:
        return self.session.run(None, {name: np.asarray(inputs[name], dtype=np.float32) for name in self.inputs})
