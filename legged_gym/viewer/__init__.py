"""A live viewer in the browser (play.py --viewer web), on viser: `scene` turns the MuJoCo geoms of a
WorldMirror into scene nodes, `page` holds the controls and read-outs, `driver` runs the rollout.

Needs the `web` extra (pip install -e ".[web]"); nothing else in legged_gym imports this package.
"""
