"""The ``cgda`` commands, a module per family; :mod:`cgda_gym.app.cli` builds
the parser from them and runs them.

- :mod:`.arguments`: argparse types and the option groups several commands share;
- :mod:`.inputs`: demonstrations read and generalized as those options say,
  and output paths checked before any work;
- :mod:`.data`: ``generalize``, ``select``, ``spec`` and ``demos``;
- :mod:`.recognition`: ``recognize``, ``loo`` and ``demo-recognition``;
- :mod:`.execution`: ``execute``, ``score``, ``robots`` and ``variants``;
- :mod:`.summary`: what ``execute`` and ``score`` print of a run's result.
"""
