#pragma once
// State-dict files {name: tensor}, the weights format of PyTorch: what Python's
// `torch.save(model.state_dict(), path)` writes (the zip format of torch >= 1.6: a
// pickle `data.pkl` plus one record per tensor storage), and what torch.load reads.
//
// libtorch 1.13's own torch::pickle_load cannot read a Python state dict: it turns the
// top-level collections.OrderedDict into None ("Expected GenericDict but got None").
// read_state_dict therefore runs its own small, strict pickle machine over data.pkl: no
// Python code is executed and no class is built; only the globals such files use are
// accepted (collections.OrderedDict, torch._utils._rebuild_tensor_v2 and
// _rebuild_parameter, torch.jit._pickle.restore_type_tag, torch.<T>Storage), and
// anything else is an InputError naming the file, the opcode or global and its offset.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <ATen/ATen.h>

namespace covernet::model {

using NamedTensors = std::vector<std::pair<std::string, at::Tensor>>;

// The named tensors of a state-dict file, in file order; each tensor owns its memory
// (contiguous, CPU, the stored dtype). Throws InputError naming the file for a missing
// file, a legacy (pre-1.6, non-zip) file, a malformed pickle, a top-level object that is
// not a dict of string -> tensor, or a storage record that is missing or too short.
NamedTensors read_state_dict(const std::filesystem::path& path);

// Writes {name: tensor} (a dict of string -> tensor, in the given order) that
// read_state_dict and Python's torch.load read, atomically (temporary file, rename).
void write_state_dict(const std::filesystem::path& path, const NamedTensors& tensors);

}  // namespace covernet::model
