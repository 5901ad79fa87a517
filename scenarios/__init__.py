"""Scenes (installed as ``warpsph.scenarios``). Each module has ``build(**options) -> Scene``
with typed keyword defaults, and runs as ``python scenarios/NAME.py`` or ``warpsph run NAME``."""
