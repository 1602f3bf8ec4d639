"""The commands in the README and docs parse as written: every `python legged_gym/scripts/*.py` line
of their code blocks goes through its script's own parser (placeholders such as <run> filled in)."""

import os
import re
import shlex

import pytest

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.scripts import deploy, evaluate, play, sim2sim, sim_go2
from legged_gym.utils import cli

PARSERS = {"train.py": cli.train_parser, "play.py": play.play_parser, "evaluate.py": evaluate.evaluate_parser,
           "sim2sim.py": sim2sim.sim2sim_parser, "deploy.py": deploy.deploy_parser,
           "sim_go2.py": sim_go2.sim_go2_parser}
DOCS = ["README.md", "pretrained/README.md", "tools/offline_gpu/README.md",
        *(os.path.join("docs", f) for f in sorted(os.listdir(os.path.join(LEGGED_GYM_ROOT_DIR, "docs")))
          if f.endswith(".md"))]  # (docs/images/ holds the README's pictures)


def commands(path: str):
    """(script, argv) of each `python legged_gym/scripts/X.py ...` in the file's code: ``` blocks and
    blocks indented by four spaces."""
    with open(os.path.join(LEGGED_GYM_ROOT_DIR, path)) as f:
        text = f.read().replace("\\\n", " ")
    fenced = [line for block in re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.S) for line in block.splitlines()]
    indented = [line for line in re.sub(r"```.*?```", "", text, flags=re.S).splitlines() if line.startswith("    ")]
    for line in fenced + indented:
        m = re.search(r"python legged_gym/scripts/(\w+\.py)(.*)", line.split("  #")[0])
        if m and m.group(1) in PARSERS:
            args = re.sub(r"\[([^\]]*)\]", r"\1", m.group(2))  # an optional part, given
            args = re.sub(r"<[^>]*>", "pretrained/go2_multiview", args).replace("...", "")
            yield m.group(1), shlex.split(args)


@pytest.mark.parametrize("path", DOCS)
def test_documented_commands_parse(path):
    for script, argv in commands(path):
        try:
            PARSERS[script]().parse_args(argv)
        except SystemExit as err:
            pytest.fail(f"{path}: {script} {shlex.join(argv)} does not parse ({err})")


def test_the_readme_shows_commands_of_every_script():
    assert {script for script, _ in commands("README.md")} == set(PARSERS)
