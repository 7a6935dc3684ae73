"""Arm-hand robot models (the KUKA LWR 4+ with a Barrett hand, and systems composed from
example-robot-data)."""
