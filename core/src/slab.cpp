#include "mi/slab.h"

#include <algorithm>

namespace mi {

SlabPlan::SlabPlan(const GridSpec& grid, int slab_count) {
  const int32_t layers = grid.cells(2);
  const int32_t count = std::clamp<int32_t>(slab_count, 1, std::max<int32_t>(layers, 1));
  first_layer_.resize(size_t(count) + 1);
  for (int32_t s = 0; s <= count; ++s) first_layer_[s] = int32_t(int64_t(layers) * s / count);
}

int SlabPlan::slabOfLayer(int32_t layer) const {
  const auto it = std::upper_bound(first_layer_.begin() + 1, first_layer_.end() - 1, layer);
  return int(it - (first_layer_.begin() + 1));
}

}  // namespace mi
