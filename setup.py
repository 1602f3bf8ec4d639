"""multiview-parkour: Go2 parkour from ego + exo depth on MuJoCo Warp."""

from setuptools import find_packages, setup

setup(
    name="multiview-parkour",
    version="0.1.0",
    description="Multi-view depth parkour for the Unitree Go2 on MuJoCo Warp (teacher PPO + DAgger student)",
    packages=find_packages(include=["legged_gym*", "rsl_rl_ext*", "terrain*"]),
    package_data={"": ["*.xml"]},
    python_requires=">=3.10",
    install_requires=[
        "torch>=2.4,<2.14",
        "mujoco==3.17.0",
        "mujoco-warp==3.17.0",
        "warp-lang==1.19.0",
        "rsl-rl-lib==5.5.1",
        "numpy",
        "trimesh",
        "opencv-python-headless",
        "tensorboard",
        "matplotlib",
        "onnx",
        "onnxscript",
        "onnxruntime",
        "scipy",
        "tqdm",
    ],
    extras_require={"test": ["pytest", "ruff"]},
)
