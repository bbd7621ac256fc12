"""The network the Python sides of the benchmarks time (train_step.py, inference_step.py,
step_bench.py): torchvision's ResNet (no weights) up to global pooling, the agent state
(6 values, as covernet's) concatenated, FC 4096, ReLU, FC to `outputs` (CoverNet: K
logits; MTP: M * (2T + 1)). The trunk of covernet's models (model/models.hpp), built in
the same order (ResNet first, then fc1, fc2), so a seed gives the same weights in each.
"""
import torch
import torchvision


class TrunkModel(torch.nn.Module):
    def __init__(self, backbone_name, outputs):
        super().__init__()
        self.backbone = getattr(torchvision.models, backbone_name)(weights=None)
        features = self.backbone.fc.in_features
        self.backbone.fc = torch.nn.Identity()
        self.fc1 = torch.nn.Linear(features + 6, 4096)
        self.fc2 = torch.nn.Linear(4096, outputs)

    def forward(self, images, state):
        return self.fc2(torch.relu(self.fc1(torch.cat([self.backbone(images), state], 1))))
