#include "autorig/core/progress.h"

#include "autorig/core/errors.h"

namespace autorig {

void check_cancel(const Progress* p) {
    if (p && p->cancel && p->cancel->load(std::memory_order_relaxed)) throw Cancelled();
}

void StageTimes::add(const std::string& name, double seconds) {
    for (auto& e : entries)
        if (e.first == name) {
            e.second += seconds;
            return;
        }
    entries.emplace_back(name, seconds);
}

double StageTimes::total() const {
    double t = 0;
    for (const auto& e : entries) t += e.second;
    return t;
}

} // namespace autorig
