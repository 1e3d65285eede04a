"""Workflows: whatever runs many renders — batches, data sets, augmentation for training.

It owns ``motionfx batch`` (one preset over many inputs, completion stamps, one Dask task per
item: :mod:`.batch`), ``motionfx dataset`` (synthesised frames with their ground-truth flow
and a manifest: :mod:`.dataset`) and motion as a data augmentation, with albumentations'
transform when it is installed (:mod:`.augment`). The connection to a Dask cluster they run
on lives one layer down, in :mod:`motionfx.rendering.cluster`, because ``render --workers``
needs it too. It may import every layer below it; only the command line imports it.
"""
