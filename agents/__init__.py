"""Learned residual compensators for presliding-env: SB3 training, evaluation, shipped zoo.

Command line: ``python -m agents {train,evaluate,compare,sweep,curves,ship}``.
"""
