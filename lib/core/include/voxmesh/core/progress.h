// Progress reporting for long phases. The library only calls the callback; the CLI
// decides whether to draw a bar (TTY) or stay quiet.
#pragma once

#include <functional>
#include <string>

namespace voxmesh {

// phase: a short name ("mesh", "write"); fraction in [0, 1]. Called from one thread.
using ProgressCallback = std::function<void(const std::string& phase, double fraction)>;

inline void report_progress(const ProgressCallback& cb, const std::string& phase, double f) {
  if (cb) cb(phase, f);
}

}  // namespace voxmesh
