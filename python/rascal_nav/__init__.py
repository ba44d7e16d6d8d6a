"""rascal-nav: navigation for a semi-autonomous planetary rover (RASC-AL).

Localization, tilting-LIDAR mapping, A* planning and a mission state machine,
after "A simple navigation framework for the RASCAL robot". The algorithms are
Rust (``rascal_nav._core``); this package is their Python face and CLI.
"""

from rascal_nav import errors
from rascal_nav._core import __version__
from rascal_nav.planning import Costmap, Plan, Planner, as_costmap, plan

__all__ = ["Costmap", "Plan", "Planner", "__version__", "as_costmap", "errors", "plan"]
