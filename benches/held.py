"""For benches that watch a mission from inside: the navigator and the simulated robot
each mission builds, held while the `with` block runs (their constructors wrapped, and
put back after)."""

from __future__ import annotations

from contextlib import contextmanager

from rascal_nav import navigator, robot


@contextmanager
def navigator_and_robot():
    """Yields a dict whose "nav" and "robot" are the latest Navigator and SimRobot built."""
    held = {}
    nav_init, robot_init = navigator.Navigator.__init__, robot.SimRobot.__init__

    def keep_nav(self, *a, **k):
        nav_init(self, *a, **k)
        held["nav"] = self

    def keep_robot(self, *a, **k):
        robot_init(self, *a, **k)
        held["robot"] = self

    navigator.Navigator.__init__, robot.SimRobot.__init__ = keep_nav, keep_robot
    try:
        yield held
    finally:
        navigator.Navigator.__init__, robot.SimRobot.__init__ = nav_init, robot_init
