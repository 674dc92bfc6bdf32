"""orthoglide-cam: G-code to checked joint tables for the Orthoglide 5-axis.

The pipeline runs one way: ``gcode`` (reader) -> ``path`` (geometry and blends) ->
``planning`` (time laws) -> ``kinematics`` (inverse models) -> ``checks`` -> ``output``.
The command line (``cli``) sits on top; the core never imports click or matplotlib.
"""

__version__ = "0.1.0"
