#!/usr/bin/env python3
"""Writes the model tests' committed fixtures (run with Debian's python3-torch 1.13):

  /usr/bin/python3 tests/model/make_fixtures.py tests/model/data

- python_state_dict.pt: torch.save of an OrderedDict state dict as Python writes one
  (collections.OrderedDict with _metadata, several dtypes, a non-contiguous view and two
  entries sharing one storage), whose values the C++ test knows by construction.
- torchvision_resnet{18,34,50}_keys.txt: "name shape" of every entry of torchvision's
  ResNet state dicts, the layout our backbones must match 1:1.

With --resnet18 OUT_DIR it instead writes what the live torchvision comparison test
reads: resnet18 weights (seeded random init, BN statistics perturbed), an input and
torchvision's pooled conv5 features for it in eval mode.
"""
import collections
import sys

import torch
import torchvision


def state_dict_fixture(path):
    base = torch.arange(12, dtype=torch.float32).reshape(3, 4)
    sd = collections.OrderedDict()
    sd["float32"] = base.clone()
    sd["float64"] = torch.tensor([0.5, -1.25], dtype=torch.float64)
    sd["float16"] = torch.tensor([1.5, 2.0, -3.0], dtype=torch.float16)
    sd["int64"] = torch.tensor(7, dtype=torch.int64)  # like num_batches_tracked
    shared = torch.arange(10, dtype=torch.float32)
    sd["view_transposed"] = base.t()  # non-contiguous: stride (1, 4)
    sd["shared_a"] = shared[2:5]      # storage offset 2
    sd["shared_b"] = shared[6:]       # same storage, offset 6
    sd._metadata = collections.OrderedDict([("", {"version": 1})])
    torch.save(sd, path)


def keys_fixture(name, path):
    model = getattr(torchvision.models, name)()
    with open(path, "w") as f:
        for k, v in model.state_dict().items():
            f.write("%s %s\n" % (k, ",".join(str(s) for s in v.shape)))


def resnet18_live(out_dir):
    torch.manual_seed(0)
    model = torchvision.models.resnet18()
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                m.running_mean.uniform_(-0.1, 0.1)
                m.running_var.uniform_(0.5, 1.5)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.1, 0.1)
    model.eval()
    torch.save(model.state_dict(), out_dir + "/resnet18.pt")
    images = torch.rand(2, 3, 64, 64)
    mean = torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1)
    std = torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)
    trunk = torch.nn.Sequential(*list(model.children())[:-1])  # the devkit's ResNetBackbone
    with torch.no_grad():
        features = torch.flatten(trunk((images - mean) / std), 1)
    torch.save({"images": images, "features": features}, out_dir + "/resnet18_io.pt")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--resnet18":
        resnet18_live(sys.argv[2])
    else:
        out = sys.argv[1]
        state_dict_fixture(out + "/python_state_dict.pt")
        for n in ("resnet18", "resnet34", "resnet50"):
            keys_fixture(n, "%s/torchvision_%s_keys.txt" % (out, n))
