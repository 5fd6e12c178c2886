"""Compact segmentation networks (torch) for CPU inference at the env's resolution.

Two architectures play the roles the paper's models play:

- :class:`RGBSegNet` (RGB only, the role of SegFormer): a 4-stage strided-conv encoder
  and a U-Net style decoder with skip connections;
- :class:`RGBDSegNet` (RGB-D, the role of EMSANet): the same RGB encoder plus a narrower
  depth encoder whose features are added to the RGB features at every stage, as
  EMSANet fuses its two branches;
- :class:`ResidualRGBDSegNet` (RGB-D, closer to EMSANet's shape): two full-width ResNet-style
  encoders (two residual blocks per stage), the depth branch fused into the RGB branch after
  every stage through squeeze-and-excitation, for the perception sweep's capacity axis.

Both map ``(B, 3, H, W)`` rgb in [0, 1] (and ``(B, 1, H, W)`` depth in metres, 0 =
invalid) to ``(B, C, H, W)`` logits. H and W must be multiples of 8 (the default 160×120
is).
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from objnav_env.core.registry import Registry

STAGES = (16, 32, 64, 96)
#: Depth is divided by this (metres) before entering the network.
DEPTH_SCALE = 5.0


def conv_bn(cin: int, cout: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)
    )


class Encoder(nn.Module):
    """Four stages of (strided conv, conv); returns the features of every stage (strides 2..16)."""

    def __init__(self, channels_in: int, widths: tuple[int, ...]) -> None:
        super().__init__()
        stages, previous = [], channels_in
        for width in widths:
            stages.append(nn.Sequential(conv_bn(previous, width, 2), conv_bn(width, width)))
            previous = width
        self.stages = nn.ModuleList(stages)

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        features = []
        for stage in self.stages:
            x = stage(x)
            features.append(x)
        return features


class Decoder(nn.Module):
    """Upsample from the deepest stage, concatenating each shallower stage's features."""

    def __init__(self, widths: tuple[int, ...], classes: int) -> None:
        super().__init__()
        blocks = []
        for deep, shallow in zip(widths[::-1][:-1], widths[::-1][1:]):
            blocks.append(conv_bn(deep + shallow, shallow))
        self.blocks = nn.ModuleList(blocks)
        self.head = nn.Conv2d(widths[0], classes, 1)

    def forward(self, features: list[torch.Tensor], size: tuple[int, int]) -> torch.Tensor:
        x = features[-1]
        for block, skip in zip(self.blocks, features[-2::-1]):
            x = F.interpolate(x, size=skip.shape[-2:], mode="bilinear", align_corners=False)
            x = block(torch.cat([x, skip], dim=1))
        return F.interpolate(self.head(x), size=size, mode="bilinear", align_corners=False)


class RGBSegNet(nn.Module):
    """RGB-only segmentation network."""

    uses_depth = False

    def __init__(self, classes: int, widths: tuple[int, ...] = STAGES) -> None:
        super().__init__()
        self.encoder = Encoder(3, widths)
        self.decoder = Decoder(widths, classes)

    def forward(self, rgb: torch.Tensor, depth: torch.Tensor | None = None) -> torch.Tensor:
        del depth
        return self.decoder(self.encoder(rgb - 0.5), rgb.shape[-2:])


class RGBDSegNet(nn.Module):
    """RGB-D segmentation network: a depth encoder fused into the RGB encoder by addition."""

    uses_depth = True

    def __init__(self, classes: int, widths: tuple[int, ...] = STAGES) -> None:
        super().__init__()
        self.rgb_encoder = Encoder(3, widths)
        self.depth_stages = Encoder(1, tuple(w // 2 for w in widths)).stages
        self.fuse = nn.ModuleList(nn.Conv2d(w // 2, w, 1) for w in widths)
        self.decoder = Decoder(widths, classes)

    def forward(self, rgb: torch.Tensor, depth: torch.Tensor | None = None) -> torch.Tensor:
        assert depth is not None, "RGBDSegNet needs depth"
        x, d = rgb - 0.5, depth / DEPTH_SCALE
        features = []
        for rgb_stage, depth_stage, fuse in zip(
            self.rgb_encoder.stages, self.depth_stages, self.fuse
        ):
            d = depth_stage(d)
            x = rgb_stage(x) + fuse(d)
            features.append(x)
        return self.decoder(features, rgb.shape[-2:])


class ResidualBlock(nn.Module):
    """ResNet's basic block: two 3×3 conv-BN layers and an identity shortcut, or where the
    block downsamples, ResNet-D's (2×2 average pooling, then a 1×1 conv-BN). ResNet-D's
    shortcut also sidesteps a heap corruption of torch 2.13's CPU build: the backward pass of a
    strided 1×1 conv (oneDNN) on channels-last input at one thread corrupts memory."""

    def __init__(self, cin: int, cout: int, stride: int = 1) -> None:
        super().__init__()
        self.body = nn.Sequential(
            conv_bn(cin, cout, stride),
            nn.Conv2d(cout, cout, 3, 1, 1, bias=False),
            nn.BatchNorm2d(cout),
        )
        if stride == 1 and cin == cout:
            self.shortcut: nn.Module = nn.Identity()
        else:
            pool = nn.AvgPool2d(stride, stride, ceil_mode=True) if stride > 1 else nn.Identity()
            self.shortcut = nn.Sequential(
                pool, nn.Conv2d(cin, cout, 1, bias=False), nn.BatchNorm2d(cout)
            )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(self.body(x) + self.shortcut(x))


class SqueezeExcitation(nn.Module):
    """Channel attention (Hu et al.): scale each channel by a gate from its global mean."""

    def __init__(self, channels: int, reduction: int = 4) -> None:
        super().__init__()
        hidden = max(4, channels // reduction)
        self.gate = nn.Sequential(
            nn.AdaptiveAvgPool2d(1),
            nn.Conv2d(channels, hidden, 1),
            nn.ReLU(inplace=True),
            nn.Conv2d(hidden, channels, 1),
            nn.Sigmoid(),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.gate(x)


class ResidualEncoder(nn.Module):
    """Four stages of residual blocks (the first strided); the features of every stage."""

    def __init__(self, channels_in: int, widths: tuple[int, ...], blocks: int = 2) -> None:
        super().__init__()
        stages, previous = [], channels_in
        for width in widths:
            layers = [ResidualBlock(previous, width, 2)]
            layers += [ResidualBlock(width, width) for _ in range(blocks - 1)]
            stages.append(nn.Sequential(*layers))
            previous = width
        self.stages = nn.ModuleList(stages)


class ResidualRGBDSegNet(nn.Module):
    """RGB-D segmentation network in EMSANet's shape: an RGB and a depth ResNet-style encoder of
    the same widths, the depth features fused into the RGB branch after every stage as
    SE(rgb) + SE(depth), and :class:`Decoder` on the fused features."""

    uses_depth = True

    def __init__(self, classes: int, widths: tuple[int, ...] = (32, 64, 128, 192)) -> None:
        super().__init__()
        self.rgb_stages = ResidualEncoder(3, widths).stages
        self.depth_stages = ResidualEncoder(1, widths).stages
        self.rgb_gates = nn.ModuleList(SqueezeExcitation(w) for w in widths)
        self.depth_gates = nn.ModuleList(SqueezeExcitation(w) for w in widths)
        self.decoder = Decoder(widths, classes)

    def forward(self, rgb: torch.Tensor, depth: torch.Tensor | None = None) -> torch.Tensor:
        assert depth is not None, "ResidualRGBDSegNet needs depth"
        x, d = rgb - 0.5, depth / DEPTH_SCALE
        features = []
        for rgb_stage, depth_stage, rgb_gate, depth_gate in zip(
            self.rgb_stages, self.depth_stages, self.rgb_gates, self.depth_gates
        ):
            x, d = rgb_stage(x), depth_stage(d)
            x = rgb_gate(x) + depth_gate(d)
            features.append(x)
        return self.decoder(features, rgb.shape[-2:])


ARCHITECTURES: Registry[nn.Module] = Registry("architecture")
ARCHITECTURES.register("rgb_segnet")(RGBSegNet)
ARCHITECTURES.register("rgbd_segnet")(RGBDSegNet)
ARCHITECTURES.register("rgbd_resnet")(ResidualRGBDSegNet)

#: Shipped model name → architecture.
MODELS: dict[str, str] = {
    "seg_rgb": "rgb_segnet",
    "seg_rgbd": "rgbd_segnet",
    # The no-shift regime: trained on frames of the evaluation domain itself.
    "seg_rgb_indomain": "rgb_segnet",
    "seg_rgbd_indomain": "rgbd_segnet",
    # As overconfident as EMSANet: trained through a 58° source camera (the sweep's compact_fov58).
    "seg_rgbd_fov58": "rgbd_segnet",
}


def fold_batch_norms(model: nn.Module) -> nn.Module:
    """Fold every eval-mode ``conv_bn`` block's BatchNorm into its conv, in place (inference
    only: same outputs up to float rounding, one op fewer per block)."""
    from torch.nn.utils.fusion import fuse_conv_bn_eval

    model.eval()
    for module in model.modules():
        if (
            isinstance(module, nn.Sequential)
            and len(module) == 3
            and isinstance(module[1], nn.BatchNorm2d)
        ):
            module[0] = fuse_conv_bn_eval(module[0], module[1])
            module[1] = nn.Identity()
    return model


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


def to_tensors(rgb, depth) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, H, W, 3) uint8 rgb and (B, H, W) float metres → network input tensors."""
    rgb_t = torch.as_tensor(rgb).permute(0, 3, 1, 2).float().div_(255.0)
    depth_t = torch.as_tensor(depth).float().unsqueeze(1)
    return rgb_t, depth_t
