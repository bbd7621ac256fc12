#include "covernet/model/activation_memory.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

#include "covernet/model/model_inputs.hpp"
#include "covernet/model/models.hpp"

namespace covernet::model {

namespace {

// A convolution's or a pooling's output side: floor((in + 2 pad - kernel) / stride) + 1.
int out_side(int in, int kernel, int stride, int pad) { return (in + 2 * pad - kernel) / stride + 1; }

// Accumulates per-sample elements as the layers are walked.
struct Walk {
  ActivationCount count;
  void tensor(double channels, int rows, int cols) {
    const double n = channels * rows * cols;
    count.saved_elements += n;
    count.largest_elements = std::max(count.largest_elements, n);
  }
};

// torchvision's BasicBlock / Bottleneck, as backbone.cpp writes them (the stride on the
// 3x3 convolution): for each conv its output (kept by the BN after it), for each ReLU
// its output; the residual sum and the last BN's output are not kept.
void basic_block(Walk& w, int in_planes, int planes, int stride, int& rows, int& cols) {
  const int r = out_side(rows, 3, stride, 1), c = out_side(cols, 3, stride, 1);
  w.tensor(planes, r, c);  // conv1
  w.tensor(planes, r, c);  // relu
  w.tensor(planes, r, c);  // conv2
  if (stride != 1 || in_planes != planes) w.tensor(planes, r, c);  // downsample conv
  w.tensor(planes, r, c);  // relu after the sum
  rows = r, cols = c;
}

void bottleneck(Walk& w, int in_planes, int planes, int stride, int& rows, int& cols) {
  const int out_planes = planes * 4;
  w.tensor(planes, rows, cols);  // conv1 (1x1)
  w.tensor(planes, rows, cols);  // relu
  const int r = out_side(rows, 3, stride, 1), c = out_side(cols, 3, stride, 1);
  w.tensor(planes, r, c);      // conv2 (3x3, stride)
  w.tensor(planes, r, c);      // relu
  w.tensor(out_planes, r, c);  // conv3 (1x1)
  if (stride != 1 || in_planes != out_planes) w.tensor(out_planes, r, c);  // downsample conv
  w.tensor(out_planes, r, c);  // relu after the sum
  rows = r, cols = c;
}

// Returns the feature width.
int resnet(Walk& w, const std::array<int, 4>& blocks, bool is_bottleneck, int rows, int cols) {
  w.tensor(3, rows, cols);  // the normalised image, conv1's input
  rows = out_side(rows, 7, 2, 3), cols = out_side(cols, 7, 2, 3);
  w.tensor(64, rows, cols);  // conv1
  w.tensor(64, rows, cols);  // relu (the max-pool's input)
  rows = out_side(rows, 3, 2, 1), cols = out_side(cols, 3, 2, 1);
  w.count.index_bytes += 8.0 * 64 * rows * cols;  // max-pool indices
  w.tensor(64, rows, cols);                       // max-pool output (layer1's input)
  int in_planes = 64;
  const std::array<int, 4> planes{64, 128, 256, 512}, strides{1, 2, 2, 2};
  for (int layer = 0; layer < 4; ++layer) {
    for (int b = 0; b < blocks[static_cast<std::size_t>(layer)]; ++b) {
      const int p = planes[static_cast<std::size_t>(layer)], s = b == 0 ? strides[static_cast<std::size_t>(layer)] : 1;
      if (is_bottleneck) {
        bottleneck(w, in_planes, p, s, rows, cols);
        in_planes = p * 4;
      } else {
        basic_block(w, in_planes, p, s, rows, cols);
        in_planes = p;
      }
    }
  }
  return in_planes;
}

int tiny(Walk& w, int rows, int cols) {
  w.tensor(3, rows, cols);
  for (int channels : {16, 32, 64}) {
    rows = out_side(rows, 3, 2, 1), cols = out_side(cols, 3, 2, 1);
    w.tensor(channels, rows, cols);  // conv
    w.tensor(channels, rows, cols);  // relu
  }
  return 64;
}

}  // namespace

ActivationCount count_activations(config::Backbone backbone, int rows, int cols, std::int64_t head_outputs) {
  if (rows < 1 || cols < 1) throw std::invalid_argument("count_activations: rows and cols must be >= 1");
  Walk w;
  int features = 0;
  switch (backbone) {
    case config::Backbone::kResNet18: features = resnet(w, {2, 2, 2, 2}, false, rows, cols); break;
    case config::Backbone::kResNet34: features = resnet(w, {3, 4, 6, 3}, false, rows, cols); break;
    case config::Backbone::kResNet50: features = resnet(w, {3, 4, 6, 3}, true, rows, cols); break;
    case config::Backbone::kTiny: features = tiny(w, rows, cols); break;
  }
  // The head (trajectory_model.cpp): cat(features, state) -> fc1 (4096) -> relu -> fc2,
  // and the loss's softmax over fc2's outputs.
  w.count.saved_elements += static_cast<double>(features + kStateDim) + 2.0 * static_cast<double>(kHiddenUnits) +
                            2.0 * static_cast<double>(head_outputs);
  return w.count;
}

double activation_bytes_per_sample(const ActivationCount& count, int element_bytes) {
  // The backward's gradients while the largest layer's saved tensors are still held.
  // Calibrated on libtorch 1.13's CPU allocations (activation_memory_test prints the
  // allocated / estimated ratios: 0.96 for the tiny net, 0.72 for ResNet-18, 0.64 for
  // ResNet-50; oneDNN's scratch memory is outside libtorch's allocator, so the
  // estimate's margin is kept rather than tuned away).
  constexpr double kTransientCopies = 1.5;
  return (count.saved_elements + kTransientCopies * count.largest_elements) * element_bytes + count.index_bytes;
}

}  // namespace covernet::model
