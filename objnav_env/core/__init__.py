"""The bottom layer: registry, did-you-mean validation, categories, the camera frame, metrics.

Nothing here imports another layer of the package.
"""
