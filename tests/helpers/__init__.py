"""Helpers shared by the tests (not tests themselves; pytest puts ``tests/`` on the path through
``pythonpath`` in ``pyproject.toml``, so a test imports ``from helpers.<module> import ...``).

- ``batch_corpus``: a corpus of real clips and a real Dask cluster on 127.0.0.1;
- ``ik_figures``: small arms built with ``Joint`` and the built-in humanoid for the IK tests;
- ``rotation_checks``: sampling rotations and comparing them up to quaternion sign;
- ``studio_figures``: small skeletons and the families of figures the studio tests start from;
- ``studio_client``: ``manikin studio`` as a subprocess, a raw viser websocket client;
- ``studio_browser``: driving the studio in Chromium (pages, sliders, a figure's pixels);
- ``waiting``: ``wait_for``, polling until a server or browser thread has done something.

Fixtures live in the ``conftest.py`` of the folder that uses them; a test module never imports
another test module.
"""
