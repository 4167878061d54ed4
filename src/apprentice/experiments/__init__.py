"""The paper's experiments on the UJI Pen Characters, and the comparison with peer libraries.

``apprentice reproduce --out DIR`` (:mod:`apprentice.experiments.reproduce`) runs them all.
"""
