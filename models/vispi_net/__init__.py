"""VISPI's multi-task panorama network: model, losses, data, training, export and evaluation.

PyTorch is used only here, to train and export; the application runs the exported ONNX model
through ONNX Runtime (plugins/inference). The contract the export meets is in models/README.md.
"""

# NYU40 ids of the semantic channels, in channel order: the structure of an empty room
# (wall, floor, door, window, ceiling, lamp), the classes `vispi synth` labels.
SEMANTIC_CLASSES = (1, 2, 8, 9, 22, 35)

# Names of the contract's outputs, in the order the network returns them.
OUTPUTS = ("depth", "normal", "semantic", "albedo", "shading", "empty", "mask")
