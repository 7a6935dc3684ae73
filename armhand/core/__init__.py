"""The shared base of armhand: what every package uses, written once.

``errors`` (the one error type with the field it names), ``validation`` (input checks that name
the field and what was expected), ``frames`` (rotations, transforms, the SO(3)/SE(3) maps),
``objects`` (object models read from meshes and point clouds), ``examples`` (the packaged example
files and the one resolver of file options), ``output`` (what the packages' command modules
share) and ``status`` (the one vocabulary of solver statuses and caps).

This layer imports no sibling package (``robots``, ``quality``, ``calib``, ``armhand.ik``,
``planning``) and nothing of the shell (``armhand.cli``, ``bench``, ``demo``, ``viewer``,
``view``); ``tests/test_layers.py`` checks that imports only go down.
"""
