"""The command-line scripts: train, play, evaluate, sim2sim, slim_checkpoint (`python -m legged_gym.scripts.<name>`)."""
