"""multiview-parkour: Go2 parkour from ego + exo depth on MuJoCo Warp."""

import os
import shutil

from setuptools import find_packages, setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))


class BuildWithRobotModel(build_py):
    """Ship the top-level resources/robots/ (the Go2 MJCF) inside the package, as legged_gym/resources/,
    so that a wheel or a git-URL install finds it (legged_gym/sim/model_builder.py looks there first)."""

    def run(self):
        super().run()
        if not self.editable_mode:
            target = os.path.join(self.build_lib, "legged_gym", "resources", "robots")
            shutil.copytree(os.path.join(HERE, "resources", "robots"), target, dirs_exist_ok=True)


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
    extras_require={
        "web": ["viser==1.1.1"],  # play.py --viewer web
        "deploy": ["cyclonedds==11.0.1"],  # deploy.py: the Go2's DDS interface (Unitree SDK 2's transport)
        "realsense": ["pyrealsense2"],  # deploy.py's onboard depth camera on the robot
        # the web viewer's browser test drives Debian's Chromium (.ci/run installs it) through Playwright;
        # the deploy tests run the controller and the simulated Go2 over DDS; setuptools >= 70.1 builds
        # wheels itself (the packaging test builds one without build isolation); pytest-xdist runs the
        # suite on two workers (pytest.ini)
        "test": ["pytest", "pytest-xdist>=3.5", "ruff", "viser==1.1.1", "playwright==1.66.1", "cyclonedds==11.0.1",
                 "setuptools>=70.1"],
    },
    cmdclass={"build_py": BuildWithRobotModel},
)
