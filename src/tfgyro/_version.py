"""The version of tfgyro, in a module of its own.

Read by the build, by the files tfgyro writes and by ``tfgyro --version``, which need not import the library.
"""

__version__ = "0.11.0"
