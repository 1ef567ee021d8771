// How many faces a worker takes at once in every parallel pass over a mesh's faces (discretize,
// bounds, decode of a mapped or windowed input). A worker holds one batch of decoded triangles,
// and of a mapped input the pages under it, at a time: the RAM planner charges that per thread
// (ram_budget.cpp, budget_resample.cpp), so the passes and the planner use this one figure.
#pragma once

#include <cstddef>

namespace mi {

inline constexpr size_t kFaceBatch = 8192;

}  // namespace mi
