#include "covernet/train/init_weights.hpp"

#include <algorithm>
#include <map>
#include <sstream>
#include <system_error>

#include "covernet/config/train_config.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::train {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kLog = "covernet train: init: ";
// The model's own set (model/models.hpp registers fixed sets and anchors under it).
constexpr const char* kSetBuffer = "trajectory_set";

bool under(const std::string& name, const std::string& prefix) {
  return name.size() > prefix.size() && name.compare(0, prefix.size(), prefix) == 0 && name[prefix.size()] == '.';
}

// The set-dependent head of every trunk model (model/models.hpp): fc2's outputs are one
// logit per set element (CoverNet), per anchor (MultiPath), per mode (MTP).
bool set_dependent(const std::string& name) { return under(name, "fc2"); }

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::ostringstream os;
  os << "[";
  for (std::size_t i = 0; i < shape.size(); ++i) os << (i ? ", " : "") << shape[i];
  os << "]";
  return os.str();
}

std::vector<std::int64_t> shape_of(const torch::Tensor& t) { return t.sizes().vec(); }

bool uses_set(config::ModelKind kind) {
  return kind == config::ModelKind::kCoverNet || kind == config::ModelKind::kMultiPath;
}

bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::equivalent(a, b, ec)) return true;
  if (!fs::is_regular_file(a, ec) || !fs::is_regular_file(b, ec)) return false;
  return io::read_file(a) == io::read_file(b);
}

// "" when the checkpoint's model predicts over this model's set, else how they differ.
// Fixed sets and anchors are in both archives (the buffer); sets read from a JSON file
// (dynamic, hybrid, speed-conditioned) are compared by their files.
std::string set_difference(const torch::Tensor& checkpoint_set, const torch::Tensor& model_set,
                           const config::ModelConfig& checkpoint_model, const config::ModelConfig& model) {
  if (checkpoint_set.defined() && model_set.defined()) {
    if (checkpoint_set.sizes() != model_set.sizes()) {
      return "another trajectory set (" + shape_text(shape_of(checkpoint_set)) + " against " +
             shape_text(shape_of(model_set)) + ")";
    }
    if (!torch::equal(checkpoint_set, model_set.to(torch::kCPU))) {
      const double d = (checkpoint_set - model_set.to(torch::kCPU)).abs().max().item<double>();
      return "another trajectory set of the same size (elements differ by up to " + std::to_string(d) + " m)";
    }
    return "";
  }
  if (checkpoint_set.defined() != model_set.defined()) return "a fixed set against a set read from a JSON file";
  if (!same_file(checkpoint_model.trajectory_set, model.trajectory_set)) {
    return "another trajectory set (" + checkpoint_model.trajectory_set.string() + " against " +
           model.trajectory_set.string() + ", or the checkpoint's file is gone)";
  }
  return "";
}

}  // namespace

json InitReport::to_json() const {
  json reinit = json::array();
  for (const Reinitialised& r : reinitialised) {
    reinit.push_back({{"name", r.name}, {"checkpoint_shape", r.checkpoint_shape}, {"model_shape", r.model_shape},
                      {"why", r.why}});
  }
  return {{"checkpoint", checkpoint.string()}, {"loaded", loaded}, {"reinitialised", reinit}, {"kept", kept},
          {"lines", lines}};
}

InitReport load_init_weights(torch::nn::Module& model, const config::ModelConfig& model_config,
                             const config::InitConfig& init) {
  const std::string where = init.checkpoint.string();
  const CheckpointTensors ck = read_checkpoint_tensors(init.checkpoint);
  const config::TrainConfig from = config::parse_train_config(ck.meta.at("config"), where + ": config");
  const bool all = init.load == config::InitLoad::kAll;
  const std::string from_what = std::string(config::name(from.model.kind)) + " with backbone " +
                                std::string(config::name(from.model.backbone));
  if (from.model.backbone != model_config.backbone) {
    throw InputError(located(where, "init.checkpoint: holds a " + from_what + "; this run's backbone is " +
                                        std::string(config::name(model_config.backbone)) +
                                        " (init needs the same backbone)"));
  }
  if (all && from.model.kind != model_config.kind) {
    throw InputError(located(where, "init.checkpoint: holds a " + from_what + "; this run trains " +
                                        std::string(config::name(model_config.kind)) +
                                        " (load \"all\" needs the same kind; \"load\": \"backbone\" takes the "
                                        "backbone only)"));
  }
  std::map<std::string, torch::Tensor> source(ck.tensors.begin(), ck.tensors.end());
  std::vector<std::pair<std::string, torch::Tensor>> targets;
  for (const auto& p : model.named_parameters(/*recurse=*/true)) targets.emplace_back(p.key(), p.value());
  for (const auto& b : model.named_buffers(/*recurse=*/true)) targets.emplace_back(b.key(), b.value());

  const auto find = [&](const std::string& n) {
    const auto it = source.find(n);
    return it == source.end() ? torch::Tensor() : it->second;
  };
  torch::Tensor model_set;
  for (const auto& [n, t] : targets) {
    if (n == kSetBuffer) model_set = t;
  }
  const std::string set_diff = all && uses_set(model_config.kind)
                                   ? set_difference(find(kSetBuffer), model_set, from.model, model_config)
                                   : std::string();
  InitReport report;
  report.checkpoint = init.checkpoint;
  torch::NoGradGuard no_grad;
  for (const auto& [n, target] : targets) {
    if (n == kSetBuffer) {
      report.kept.push_back(n);  // the set this model's config names
      continue;
    }
    if (!all && !under(n, "backbone")) {
      report.kept.push_back(n);
      continue;
    }
    const torch::Tensor t = find(n);
    InitReport::Reinitialised r{n, t.defined() ? shape_of(t) : std::vector<std::int64_t>{}, shape_of(target), ""};
    if (!t.defined()) {
      r.why = "not in the checkpoint";
    } else if (t.sizes() != target.sizes()) {
      r.why = set_dependent(n) ? "the set-dependent head: " + (set_diff.empty() ? "another output size" : set_diff)
                               : "another shape";
    } else if (!set_diff.empty() && set_dependent(n)) {
      r.why = "the set-dependent head: " + set_diff;
    } else if (t.scalar_type() != target.scalar_type()) {
      r.why = "another dtype";
    }
    if (!r.why.empty()) {
      report.reinitialised.push_back(std::move(r));
      continue;
    }
    target.copy_(t);
    report.loaded.push_back(n);
  }
  const int epoch = ck.meta.at("state").value("epoch", 0);
  report.lines.push_back(std::string(kLog) + "loaded " + std::to_string(report.loaded.size()) + " of " +
                         std::to_string(targets.size()) + " tensors (load " + std::string(config::name(init.load)) +
                         ") from " + where + " (a " + from_what + " after " + std::to_string(epoch) + " epochs)");
  for (const InitReport::Reinitialised& r : report.reinitialised) {
    report.lines.push_back(std::string(kLog) + r.name + " re-initialised: the checkpoint's " +
                           (r.checkpoint_shape.empty() && r.why == "not in the checkpoint"
                                ? std::string("has none")
                                : "is " + shape_text(r.checkpoint_shape)) +
                           ", this model's " + shape_text(r.model_shape) + " (" + r.why + ")");
  }
  if (init.head == config::InitHead::kError && !report.reinitialised.empty()) {
    std::string list;
    for (const InitReport::Reinitialised& r : report.reinitialised) {
      list += (list.empty() ? "" : "; ") + r.name + " " + shape_text(r.checkpoint_shape) + " against " +
              shape_text(r.model_shape) + " (" + r.why + ")";
    }
    throw InputError(located(where, "init.head is \"error\" and " + std::to_string(report.reinitialised.size()) +
                                        " tensors do not fit this model: " + list +
                                        " (\"head\": \"reinit\" leaves them freshly initialised)"));
  }
  return report;
}

std::vector<torch::Tensor> freeze_parameters(torch::nn::Module& model, const config::InitConfig& init) {
  std::vector<torch::Tensor> trainable;
  std::vector<bool> used(init.freeze.size(), false);
  std::string some_names;
  std::size_t listed = 0;
  for (auto& p : model.named_parameters(/*recurse=*/true)) {
    bool frozen = false;
    for (std::size_t i = 0; i < init.freeze.size(); ++i) {
      if (p.key() == init.freeze[i] || under(p.key(), init.freeze[i])) used[i] = frozen = true;
    }
    if (listed++ < 6) some_names += (some_names.empty() ? "" : ", ") + p.key();
    if (frozen) {
      p.value().set_requires_grad(false);
    } else {
      trainable.push_back(p.value());
    }
  }
  for (std::size_t i = 0; i < init.freeze.size(); ++i) {
    if (!used[i]) {
      throw InputError("config: init.freeze: '" + init.freeze[i] + "' names no parameter of the model (" +
                       some_names + ", ...)");
    }
  }
  if (trainable.empty()) throw InputError("config: init.freeze: freezes every parameter; nothing would train");
  return trainable;
}

void keep_frozen_batchnorm_in_eval(torch::nn::Module& model, const config::InitConfig& init) {
  if (init.freeze.empty()) return;
  for (const auto& m : model.named_modules(/*name_prefix=*/"", /*include_self=*/false)) {
    torch::nn::Module* mod = m.value().get();
    const bool batchnorm = dynamic_cast<torch::nn::BatchNorm1dImpl*>(mod) ||
                           dynamic_cast<torch::nn::BatchNorm2dImpl*>(mod) ||
                           dynamic_cast<torch::nn::BatchNorm3dImpl*>(mod);
    if (batchnorm && init.frozen(m.key())) mod->eval();
  }
}

}  // namespace covernet::train
