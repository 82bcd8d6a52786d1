"""numba kernels of the shipped blocks: the per-sample equations each block's compiled form runs.

Imported only when a compiled loop is built (importing the blocks loads no numba). Each module
holds the kernels of the block module of the same name; a block's ``kernel(kctx)`` method packs its
typed parameter record (a tuple of arrays and scalars, one row per run) and names its kernel
functions here. :mod:`auvcli.simulate.compiled` writes the fused loop calling them; see
:mod:`auvcli.simulate.kernel` for the protocol.
"""
