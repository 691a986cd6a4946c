#pragma once
// Deterministic parallel loops: each index is processed exactly once and must
// write only its own outputs, so results do not depend on the thread count.
#include <cstddef>
#include <functional>

namespace autorig {

/// More threads than this are never started: past the cores, threads only cost memory
/// (a stack each), and thousands can exhaust the process's limit.
constexpr int kMaxThreads = 256;

/// 0 means all hardware threads; negative values are treated as 1, values above
/// kMaxThreads as kMaxThreads.
int resolve_threads(int threads);

/// Calls fn(i) for every i in [0, n) on up to `threads` threads (0 = all cores).
/// Indices are handed out dynamically; fn must not depend on the order.
/// The first exception thrown by fn is rethrown on the calling thread.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

} // namespace autorig
