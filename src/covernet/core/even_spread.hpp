#pragma once
// At most `max` of a sequence's items, spread evenly over it: used wherever a split is
// capped (training samples, evaluation tokens), because split files list tokens scene by
// scene and a prefix would be a handful of scenes.

#include <cstddef>
#include <utility>
#include <vector>

namespace covernet {

// `items` when max is 0 or there are no more than max of them; otherwise item
// floor(i * n / max) for i = 0 .. max - 1 (strictly increasing as n > max: order kept).
template <typename T>
std::vector<T> even_spread(std::vector<T> items, std::size_t max) {
  const std::size_t n = items.size();
  if (max == 0 || n <= max) return items;
  std::vector<T> out;
  out.reserve(max);
  for (std::size_t i = 0; i < max; ++i) out.push_back(std::move(items[i * n / max]));
  return out;
}

}  // namespace covernet
